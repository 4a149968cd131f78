//! §4.1 of the paper: the fully actuated manipulator (Eqs. 48-53), and
//! Lemma 1 against the exact root count.

use designer::fully::{ModalGains, design_fully};
use designer::mode::ModalEquation;
use designer::spectrum::SpectrumOptions;
use nalgebra::{DMatrix, dmatrix};
use rand::{RngExt, SeedableRng};

fn manipulator() -> models::LinearPlant {
    let path = std::path::PathBuf::from(format!(
        "{}/../plants/manipulator.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    ));
    let file = wire::PlantFile::load(&path).expect("plant file");
    models::Plant::from_file(&file).linearize()
}

fn assert_close(name: &str, got: &DMatrix<f64>, published: &DMatrix<f64>, tol: f64) {
    println!("{name}: computed {got:.4} published {published:.4}");
    assert!((got - published).amax() <= tol, "{name}: {got} vs {published}");
}

#[test]
fn eq49_to_53_manipulator_design_with_the_papers_gains() {
    let gains = ModalGains::Given { kp: vec![-200.0, -240.0], kdp: vec![80.0, 100.0] };
    let d = design_fully(&manipulator(), 0.1, &gains, &SpectrumOptions::default()).unwrap();
    let k: Vec<f64> = d.modal.stiffnesses.clone();
    println!("modal stiffnesses {k:?}, published -23.7834, -89.0607 (Eq. 50)");
    assert!((k[0] + 23.7834).abs() < 5e-4 && (k[1] + 89.0607).abs() < 5e-4);
    assert_close("T (Eq. 49)", &d.modal.modal_matrix, &dmatrix![-1.6775, -5.7995; -4.3073, 4.6655], 5e-4);
    assert_close("Kp (Eq. 53)", &d.kp, &dmatrix![-8.1821, -3.4168; -3.4168, -6.8776], 5e-4);
    assert_close("Kdp (Eq. 53)", &d.kdp, &dmatrix![3.3418, 1.3399; 1.3399, 2.7615], 5e-4);
    assert!(d.modes.iter().all(|m| m.stable && m.lemma1_stable == Some(true)));
    let worst_mode = d.modes.iter().map(|m| m.abscissa).fold(f64::NEG_INFINITY, f64::max);
    println!("abscissa of the coupled loop {}, of the worst mode {worst_mode}", d.abscissa);
    assert!(d.abscissa < 0.0);
    assert!((d.abscissa - worst_mode).abs() < 1e-9, "decoupling: the loop's spectrum is the modes'");
}

#[test]
fn automatic_gains_decay_at_least_one_and_a_half_times_faster() {
    let plant = manipulator();
    let opts = SpectrumOptions::default();
    let paper = ModalGains::Given { kp: vec![-200.0, -240.0], kdp: vec![80.0, 100.0] };
    let paper = design_fully(&plant, 0.1, &paper, &opts).unwrap();
    let auto = design_fully(&plant, 0.1, &ModalGains::FastestDecay, &opts).unwrap();
    println!("abscissa: paper's gains {}, automatic {}", paper.abscissa, auto.abscissa);
    assert!(auto.abscissa <= 1.5 * paper.abscissa);
    assert!((auto.abscissa + 10.0).abs() < 1e-8, "the optimum is -1/tau");
}

#[test]
fn fastest_decay_gains_are_locally_optimal() {
    let opts = SpectrumOptions::default();
    let (m, c, k, tau) = (1.0, 0.0, -23.7834, 0.1);
    let (kp, kdp, s0) = designer::mode::fastest_decay_gains(m, c, k, tau);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for _ in 0..100 {
        let e = ModalEquation {
            mass: m,
            damping: c,
            stiffness: k,
            kp: kp * (1.0 + rng.random_range(-0.05..0.05)),
            kdp: kdp * (1.0 + rng.random_range(-0.05..0.05)),
            tau,
        };
        assert!(e.rightmost(0.0, &opts).unwrap().abscissa() > s0, "{e:?}");
    }
}

/// Lemma 1 in closed form and the exact root count agree on random modes;
/// both are independent of each other (O3).
#[test]
fn lemma1_agrees_with_the_root_count_on_random_modes() {
    let opts = SpectrumOptions::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let (mut stable, mut total) = (0, 0);
    for _ in 0..3000 {
        let tau = rng.random_range(0.05..2.0);
        let unit = (std::f64::consts::PI / tau).powi(2);
        // Sample (k - kp)/m and kdp/m where the triangles of the chart lie.
        let e = ModalEquation {
            mass: rng.random_range(0.2..5.0),
            damping: 0.0,
            stiffness: rng.random_range(-50.0..50.0),
            kp: 0.0,
            kdp: 0.0,
            tau,
        };
        let a = rng.random_range(-0.5..10.0) * unit;
        let b = rng.random_range(-3.0..3.0) * unit;
        let e = ModalEquation { kp: e.stiffness - e.mass * a, kdp: e.mass * b, ..e };
        let lemma = e.lemma1_stable().unwrap();
        let spectrum = e.unstable_roots(&opts).unwrap();
        assert!(spectrum.resolved, "{e:?}: N = {}", spectrum.nodes);
        assert_eq!(lemma, spectrum.unstable_count() == 0, "{e:?}: {:?}", spectrum.roots);
        stable += usize::from(lemma);
        total += 1;
    }
    println!("{stable} of {total} random modes stable");
    assert!(stable > 200, "the sample must contain stable modes");
}
