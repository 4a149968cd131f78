//! Residual checks: `acceleration()` solves `M(q) q'' + p(q, q') = B(q) u`,
//! a linear plant's acceleration is `M⁻¹(B u - C q' - K q)` (checked against
//! an LU solve), and a linear plant's numerical linearization returns its
//! matrices.

mod common;

use common::{Rng, load};
use models::{LinearModel, ModelError, Plant, numerical_jacobians};
use nalgebra::{DMatrix, DVector};
use wire::PlantFile;

/// `max_i |(M q'' + p - B u)_i| / max(|M q''|, |p|, |B u|)` at one state.
fn residual(plant: &Plant, q: &[f64], qd: &[f64], u: &[f64]) -> f64 {
    let (n, m) = (plant.dof(), plant.inputs());
    let (mut mm, mut p, mut b, mut qdd) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n * m], vec![0.0; n]);
    plant.mass_matrix(q, &mut mm);
    plant.bias(q, qd, &mut p);
    plant.input_matrix(q, &mut b);
    plant.acceleration(q, qd, u, &mut qdd);
    let mm = DMatrix::from_row_slice(n, n, &mm);
    let b = DMatrix::from_row_slice(n, m, &b);
    let inertia = &mm * DVector::from_column_slice(&qdd);
    let forcing = &b * DVector::from_column_slice(u);
    let p = DVector::from_column_slice(&p);
    let scale = inertia.amax().max(p.amax()).max(forcing.amax());
    (&inertia + &p - &forcing).amax() / scale
}

#[test]
fn mechanisms_acceleration_solves_equation_of_motion() {
    let mut rng = Rng::new(7);
    for name in ["manipulator", "dip-cart"] {
        let (_, plant) = load(name);
        let mut worst = 0.0_f64;
        for _ in 0..1000 {
            let q = [rng.uniform(-7.0, 7.0), rng.uniform(-7.0, 7.0)];
            let qd = [rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0)];
            let u: Vec<f64> = (0..plant.inputs()).map(|_| rng.uniform(-5.0, 5.0)).collect();
            worst = worst.max(residual(&plant, &q, &qd, &u));
        }
        println!("{name}: worst relative residual of M q'' + p - B u over 1000 states = {worst:.2e}");
        assert!(worst < 1e-12);
    }
}

/// A random linear plant: n DOF, m inputs, SPD mass, symmetric stiffness,
/// general damping.
fn random_linear(rng: &mut Rng, n: usize, m: usize) -> LinearModel {
    let a = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
    let mass = &a * a.transpose() + DMatrix::identity(n, n) * 0.5;
    let s = DMatrix::from_fn(n, n, |_, _| rng.uniform(-3.0, 3.0));
    let stiffness = (&s + s.transpose()) * 0.5;
    let damping = DMatrix::from_fn(n, n, |_, _| rng.uniform(-0.2, 0.5));
    let input = DMatrix::from_fn(n, m, |_, _| rng.uniform(-2.0, 2.0));
    LinearModel::new(mass, Some(damping), stiffness, input).expect("a valid random plant")
}

#[test]
fn linear_acceleration_is_m_inverse_of_forcing() {
    let mut rng = Rng::new(11);
    for (n, m) in [(1, 1), (3, 2), (7, 3), (50, 4)] {
        let model = random_linear(&mut rng, n, m);
        let lu = model.mass().clone().lu();
        let plant = Plant::Linear(model.clone());
        let mut worst = 0.0_f64;
        let mut worst_residual = 0.0_f64;
        for _ in 0..20 {
            let q = DVector::from_fn(n, |_, _| rng.uniform(-1.0, 1.0));
            let qd = DVector::from_fn(n, |_, _| rng.uniform(-1.0, 1.0));
            let u = DVector::from_fn(m, |_, _| rng.uniform(-1.0, 1.0));
            let forcing = model.input() * &u - model.damping() * &qd - model.stiffness() * &q;
            let want = lu.solve(&forcing).expect("M is invertible");
            let mut qdd = vec![0.0; n];
            plant.acceleration(q.as_slice(), qd.as_slice(), u.as_slice(), &mut qdd);
            let err = (DVector::from_column_slice(&qdd) - &want).amax() / want.amax();
            worst = worst.max(err);
            worst_residual = worst_residual.max(residual(&plant, q.as_slice(), qd.as_slice(), u.as_slice()));
        }
        println!("n = {n:>2}, m = {m}: |q'' - LU solve| {worst:.1e}, residual {worst_residual:.1e}");
        assert!(worst < 1e-10 && worst_residual < 1e-12);
    }
}

#[test]
fn linear_energy_and_linearization() {
    let mut rng = Rng::new(3);
    let model = random_linear(&mut rng, 5, 2);
    let plant = Plant::Linear(model.clone());
    let q = DVector::from_fn(5, |_, _| rng.uniform(-1.0, 1.0));
    let qd = DVector::from_fn(5, |_, _| rng.uniform(-1.0, 1.0));
    let want = 0.5 * (qd.dot(&(model.mass() * &qd)) + q.dot(&(model.stiffness() * &q)));
    let e = plant.energy(q.as_slice(), qd.as_slice());
    assert!((e - want).abs() < 1e-13 * want.abs().max(1.0), "{e} vs {want}");

    let exact = plant.linearize();
    assert_eq!(&exact.mass, model.mass());
    assert_eq!(&exact.stiffness, model.stiffness());
    assert_eq!(&exact.damping, model.damping());
    assert_eq!(&exact.input, model.input());
    let numerical = numerical_jacobians(&plant);
    for (name, a, b) in [
        ("M", &numerical.mass, &exact.mass),
        ("C", &numerical.damping, &exact.damping),
        ("K", &numerical.stiffness, &exact.stiffness),
        ("B", &numerical.input, &exact.input),
    ] {
        let err = (a - b).amax() / b.amax();
        println!("{name}: numerical vs stored {err:.1e}");
        assert!(err < 1e-12, "{name}");
    }
}

#[test]
fn plant_files_build_plants() {
    let (file, plant) = load("manipulator");
    assert!(matches!(plant, Plant::Manipulator(_)));
    assert_eq!((plant.dof(), plant.inputs(), plant.coordinates()), (2, 2, file.coordinates()));
    let (file, plant) = load("dip-cart");
    assert!(matches!(plant, Plant::DipCart(_)));
    assert_eq!((plant.dof(), plant.inputs(), plant.coordinates()), (2, 1, file.coordinates()));

    let text = "[linear]\nmass = [[2.0, 0.0], [0.0, 1.0]]\nstiffness = [[1.0, 0.5], [0.5, 1.0]]\n\
                input = [[1.0], [0.0]]\ncoordinates = [\"x\", \"phi\"]\n";
    let file = PlantFile::from_toml_str("lin.toml", text).expect("valid");
    let plant = Plant::from_file(&file);
    assert_eq!((plant.dof(), plant.inputs(), plant.coordinates()), (2, 1, vec!["x".into(), "phi".into()]));
    let mut b = [0.0; 2];
    plant.input_matrix(&[0.0; 2], &mut b);
    assert_eq!(b, [1.0, 0.0]);
    let mut m = [0.0; 4];
    plant.mass_matrix(&[0.0; 2], &mut m);
    assert_eq!(m, [2.0, 0.0, 0.0, 1.0]);

    // Files built by hand are checked by try_from_file.
    let mut bad = file.clone();
    bad.linear = None;
    assert_eq!(Plant::try_from_file(&bad), Err(ModelError::NotExactlyOneModel));
    let mut bad = file;
    if let Some(l) = bad.linear.as_mut() {
        l.mass = vec![vec![1.0, 2.0], vec![2.0, 1.0]];
    }
    assert_eq!(Plant::try_from_file(&bad), Err(ModelError::MassNotPositiveDefinite));
    let (mut file, _) = load("dip-cart");
    if let Some(wire::ModelSpec::DipCart(p)) = file.model.as_mut() {
        p.link2_length = 0.0;
    }
    let e = Plant::try_from_file(&file);
    assert!(matches!(e, Err(ModelError::BadParameter { field: "link2_length", .. })), "{e:?}");
}
