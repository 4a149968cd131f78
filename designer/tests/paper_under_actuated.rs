//! §4.2 of the paper: the double inverted pendulum on a cart (Eqs. 57-64,
//! Figs. 5-6), each figure printed beside the published one.

use designer::spectrum::SpectrumOptions;
use designer::under::design::{TauChoice, design_under};
use designer::under::step1::position_feedback;
use nalgebra::{DMatrix, DVector};

fn dip() -> models::LinearPlant {
    let path = std::path::PathBuf::from(format!(
        "{}/../plants/dip-cart.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    ));
    models::Plant::from_file(&wire::PlantFile::load(&path).expect("plant file")).linearize()
}

fn weights() -> (DMatrix<f64>, DMatrix<f64>) {
    (DMatrix::identity(4, 4), DMatrix::identity(1, 1))
}

#[test]
fn eq62_suboptimal_position_gain_and_eq63_frequencies() {
    let (q, r) = weights();
    let s1 = position_feedback(&dip(), &q, &r).unwrap();
    println!("Kp = {:.4} (Eq. 62: [41.0562, -32.4579])", s1.kp);
    assert!((s1.kp[(0, 0)] - 41.0562).abs() < 5e-4 && (s1.kp[(0, 1)] + 32.4579).abs() < 5e-4);
    let omega: Vec<f64> = s1.eigenpairs.iter().map(|e| e.s.im).collect();
    println!("omega = {omega:?} (Eq. 63: 1.5112, 10.6642)");
    assert!((omega[0] - 1.5112).abs() < 5e-4 && (omega[1] - 10.6642).abs() < 5e-4);
    assert!(s1.on_axis && s1.simple && s1.a1 && s1.a2);
}

#[test]
fn eq63_eigenvectors_belong_to_the_other_frequencies() {
    // The paper lists y = [1, 0.2474] against 1.5112 rad/s; it belongs to
    // 10.6642, and y = [1, 0.9442] to 1.5112 (likewise the z's).
    let (q, r) = weights();
    let plant = dip();
    let s1 = position_feedback(&plant, &q, &r).unwrap();
    let y: Vec<Vec<f64>> = s1.eigenpairs.iter().map(|e| e.right.iter().map(|v| v.re).collect()).collect();
    // The paper's z is for theta'' + K~ theta = B~ u, i.e. M z here, normalized.
    let z: Vec<Vec<f64>> = s1
        .eigenpairs
        .iter()
        .map(|e| {
            let mz = plant.mass.map(nalgebra::Complex::from) * DVector::from_column_slice(&e.left);
            let big = mz.iter().copied().max_by(|a, b| a.norm().total_cmp(&b.norm())).unwrap();
            mz.iter().map(|v| (v / big).re).collect()
        })
        .collect();
    println!("omega 1.5112: y = {:?}, z = {:?}; omega 10.6642: y = {:?}, z = {:?}", y[0], z[0], y[1], z[1]);
    // Eigenvectors are defined up to a factor: compare up to sign.
    let close = |a: &[f64], b: [f64; 2]| {
        [1.0, -1.0].iter().any(|f| (f * a[0] - b[0]).abs() < 5e-4 && (f * a[1] - b[1]).abs() < 5e-4)
    };
    assert!(close(&y[0], [1.0, 0.9442]) && close(&y[1], [1.0, 0.2474]));
    assert!(close(&z[0], [-0.2474, 1.0]) && close(&z[1], [0.9442, -1.0]));
}

#[test]
fn eq64_sensitivity_inequalities_and_the_papers_design() {
    let (q, r) = weights();
    let d =
        design_under(&dip(), &q, &r, &[13.4, -22.5], TauChoice::Given(0.14), 1.0, &SpectrumOptions::default()).unwrap();
    let published = [[-1.42, -1.34], [5.26, 1.29]];
    for (s, want) in d.sensitivity.iter().zip(published) {
        let factor = s.coeffs[0] / want[0];
        println!("omega {:.4}: {:?} = {factor:.4} x {want:?} (Eq. 64)", s.s.im, s.coeffs);
        assert!(factor > 0.0, "same direction");
        assert!((s.coeffs[1] / s.coeffs[0] / (want[1] / want[0]) - 1.0).abs() < 0.02, "ratio within 2%");
    }
    assert_eq!(d.violation, None, "Kdp = [13.4, -22.5] is feasible");
    println!("abscissa at tau = 0.14: {}", d.abscissa);
    assert!(d.abscissa < 0.0);
    let (lo, hi) = d.interval_of_tau().expect("0.14 in a stable interval");
    println!(
        "stable interval ({lo}, {hi}); critical delays {:?}",
        d.critical_delays.iter().map(|c| (c.tau, c.omega)).collect::<Vec<_>>()
    );
    assert_eq!(lo, 0.0);
    assert!(hi > 0.14 && hi < 0.3, "Fig. 6 crosses zero again before 0.3");
    assert!((hi - d.critical_delays[0].tau).abs() < 1e-12);
}

#[test]
fn best_tau_of_the_papers_kdp_is_near_its_choice() {
    let (q, r) = weights();
    let d = design_under(&dip(), &q, &r, &[13.4, -22.5], TauChoice::Best, 1.0, &SpectrumOptions::default()).unwrap();
    println!("best tau {} with abscissa {} (the paper chose 0.14)", d.tau, d.abscissa);
    assert!((d.tau - 0.14).abs() < 0.01);
}
