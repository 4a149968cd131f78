//! RK4 convergence order on a linear oscillator with a constant input
//! (zero-order hold), against the exact solution: the global error at a fixed
//! time falls by ~16 when dt halves.

use models::{LinearModel, Plant, Rk4};
use nalgebra::DMatrix;

/// `2 q'' + 8 q = 4 u`: ω = 2 rad/s, static deflection u/2.
fn oscillator() -> Plant {
    let m = DMatrix::from_element(1, 1, 2.0);
    let k = DMatrix::from_element(1, 1, 8.0);
    let b = DMatrix::from_element(1, 1, 4.0);
    Plant::Linear(LinearModel::new(m, None, k, b).expect("valid"))
}

/// `max(|q - q_exact|, |q' - q'_exact| / ω)` at t = 2 s from q = 1, q' = 0, u = 1.
fn error(dt: f64) -> f64 {
    let plant = oscillator();
    let (w, u, t_end) = (2.0_f64, 1.0, 2.0);
    let steps = (t_end / dt).round() as usize;
    let (mut q, mut qd) = ([1.0], [0.0]);
    let mut rk4 = Rk4::new(1);
    for _ in 0..steps {
        rk4.step(&plant, &mut q, &mut qd, &[u], dt);
    }
    let q_eq = 0.5 * u;
    let exact_q = q_eq + (1.0 - q_eq) * (w * t_end).cos();
    let exact_v = -(1.0 - q_eq) * w * (w * t_end).sin();
    (q[0] - exact_q).abs().max((qd[0] - exact_v).abs() / w)
}

#[test]
fn rk4_is_fourth_order() {
    let dts = [0.1, 0.05, 0.025, 0.0125];
    let errors: Vec<f64> = dts.iter().map(|&dt| error(dt)).collect();
    for (pair, dt) in errors.windows(2).zip(&dts[1..]) {
        let ratio = pair[0] / pair[1];
        println!("dt = {dt:<7} error {:.3e}  ratio {ratio:.2} (order {:.2})", pair[1], ratio.log2());
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }
}

/// A step of dt = 0 changes nothing; the state of a plant at rest at its
/// static deflection stays there.
#[test]
fn equilibrium_is_kept() {
    let plant = oscillator();
    let (mut q, mut qd) = ([0.5], [0.0]);
    let mut rk4 = Rk4::new(1);
    for _ in 0..1000 {
        rk4.step(&plant, &mut q, &mut qd, &[1.0], 0.01);
    }
    assert_eq!((q, qd), ([0.5], [0.0]));
}
