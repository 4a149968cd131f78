//! The predicted noise covariance (designer::noise, the frequency integral)
//! against two independent methods: the continuous Lyapunov equation for an
//! undelayed loop, and the exact discrete-time model of the sampled loop the
//! stack runs (zero-order hold, delay line, held noise), whose stationary
//! covariance is the fixed point of `Σ = F Σ Fᵀ + G W Gᵀ`.

use std::path::Path;

use designer::lyapunov::lyap;
use designer::noise::{Covariance, Feedback, NoiseError, SensorNoise, covariance};
use models::LinearPlant;
use nalgebra::DMatrix;

fn dip() -> LinearPlant {
    let path = std::path::PathBuf::from(format!(
        "{}/../plants/dip-cart.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    ));
    models::Plant::from_file(&wire::PlantFile::load(&path).expect("plant file")).linearize()
}

fn controller(name: &str) -> wire::ControllerFile {
    let path = Path::new(&std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR"))
        .join("../controllers")
        .join(name);
    wire::ControllerFile::load(&path).expect("controller file")
}

fn pdp_paper() -> Feedback {
    Feedback::of_controller(&controller("dip-cart-pdp-paper.toml"), None).expect("PDP feedback")
}

fn lqr_gain() -> DMatrix<f64> {
    let k = controller("dip-cart-lqr.toml").lqr.expect("lqr").state_gain;
    DMatrix::from_row_slice(1, 4, &k.concat())
}

fn relative(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// LQR reading noisy positions and velocities, no delay, no hold: the
/// covariance of `x' = A x + B_w w` solves `A X + X Aᵀ + B_w S B_wᵀ = 0`.
/// The held noise is white to within `ω Ts` for Ts = 1e-7 s.
#[test]
fn undelayed_lqr_matches_the_lyapunov_equation() {
    let plant = dip();
    let k = lqr_gain();
    let noise = SensorNoise { position_power: 2e-9, velocity_power: 5e-9, sample_time_s: 1e-7 };
    let predicted = covariance(&plant, &Feedback::lqr(&k), &noise, 0.0).unwrap();
    let minv_b = plant.mass.clone().lu().solve(&plant.input).unwrap();
    let mut a = DMatrix::zeros(4, 4);
    a.view_mut((0, 2), (2, 2)).fill_diagonal(1.0);
    let stiffness = plant.mass.clone().lu().solve(&plant.stiffness).unwrap();
    a.view_mut((2, 0), (2, 4)).copy_from(&(-&minv_b * &k));
    let lower = a.view((2, 0), (2, 2)) - stiffness;
    a.view_mut((2, 0), (2, 2)).copy_from(&lower);
    let mut b_w = DMatrix::zeros(4, 4);
    b_w.view_mut((2, 0), (2, 4)).copy_from(&(-&minv_b * &k));
    let s = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![2e-9, 2e-9, 5e-9, 5e-9]));
    let x = lyap(&a, &(&b_w * s * b_w.transpose())).unwrap();
    let (xq, xv) = (x.view((0, 0), (2, 2)).into_owned(), x.view((2, 2), (2, 2)).into_owned());
    println!("Lyapunov q: {xq:.6e}\nfrequency q: {:.6e}", predicted.position);
    assert!(relative(&predicted.position, &xq) < 1e-5, "{}", relative(&predicted.position, &xq));
    assert!(relative(&predicted.velocity, &xv) < 1e-5, "{}", relative(&predicted.velocity, &xv));
}

/// The sampled loop exactly: state `[q; q'; y_{k-1}; ...; y_{k-N}]` with
/// `y = q + n`, `u_k = -Σ_j A_j y_{k - d_j} - V (q'_k + m_k)` held for one
/// tick, the plant discretized by the matrix exponential. Returns the
/// covariances of q_k, q'_k and u_k.
fn exact_digital(plant: &LinearPlant, feedback: &Feedback, noise: &SensorNoise, h: f64) -> Covariance {
    let (n, m) = (plant.dof(), plant.inputs());
    let lu = plant.mass.clone().lu();
    let mut cont = DMatrix::zeros(2 * n + m, 2 * n + m);
    cont.view_mut((0, n), (n, n)).fill_diagonal(1.0);
    cont.view_mut((n, 0), (n, n)).copy_from(&-lu.solve(&plant.stiffness).expect("M invertible"));
    cont.view_mut((n, n), (n, n)).copy_from(&-lu.solve(&plant.damping).expect("M invertible"));
    cont.view_mut((n, 2 * n), (n, m)).copy_from(&lu.solve(&plant.input).expect("M invertible"));
    let e = (cont * h).exp();
    let (phi, gamma) = (e.view((0, 0), (2 * n, 2 * n)).into_owned(), e.view((0, 2 * n), (2 * n, m)).into_owned());
    let taps: Vec<usize> = feedback.position.iter().map(|(d, _)| (d / h).round() as usize).collect();
    let depth = taps.iter().copied().max().unwrap_or(0);
    let dim = 2 * n + depth * n;
    let velocity_channels = if feedback.velocity.is_some() { n } else { 0 };
    let r = n + velocity_channels;
    // u_k = L X_k + L_w w_k.
    let (mut l, mut l_w) = (DMatrix::zeros(m, dim), DMatrix::zeros(m, r));
    for ((_, a), &tap) in feedback.position.iter().zip(&taps) {
        if tap == 0 {
            let block = l.view((0, 0), (m, n)) - a;
            l.view_mut((0, 0), (m, n)).copy_from(&block);
            let block = l_w.view((0, 0), (m, n)) - a;
            l_w.view_mut((0, 0), (m, n)).copy_from(&block);
        } else {
            let col = 2 * n + (tap - 1) * n;
            let block = l.view((0, col), (m, n)) - a;
            l.view_mut((0, col), (m, n)).copy_from(&block);
        }
    }
    if let Some(v) = &feedback.velocity {
        l.view_mut((0, n), (m, n)).copy_from(&-v);
        l_w.view_mut((0, n), (m, n)).copy_from(&-v);
    }
    let mut f = DMatrix::zeros(dim, dim);
    let mut g = DMatrix::zeros(dim, r);
    f.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&phi);
    let gl = &gamma * &l;
    let block = f.view((0, 0), (2 * n, dim)) + &gl;
    f.view_mut((0, 0), (2 * n, dim)).copy_from(&block);
    g.view_mut((0, 0), (2 * n, r)).copy_from(&(&gamma * &l_w));
    if depth > 0 {
        // y_k = q_k + n_k enters the line; older entries shift by one.
        f.view_mut((2 * n, 0), (n, n)).fill_diagonal(1.0);
        g.view_mut((2 * n, 0), (n, n)).fill_diagonal(1.0);
        for i in 1..depth {
            f.view_mut((2 * n + i * n, 2 * n + (i - 1) * n), (n, n)).fill_diagonal(1.0);
        }
    }
    let ts = noise.sample_time_s;
    let w = DMatrix::from_fn(r, r, |i, j| {
        if i != j {
            0.0
        } else if i < n {
            noise.position_power / ts
        } else {
            noise.velocity_power / ts
        }
    });
    // Smith's doubling: Σ = Σ_i F^i Q F^iᵀ.
    let mut sigma = &g * &w * g.transpose();
    let mut power = f;
    for _ in 0..40 {
        sigma = &sigma + &power * &sigma * power.transpose();
        power = &power * &power;
    }
    Covariance {
        position: sigma.view((0, 0), (n, n)).into_owned(),
        velocity: sigma.view((n, n), (n, n)).into_owned(),
        input: &l * &sigma * l.transpose() + &l_w * &w * l_w.transpose(),
    }
}

/// Relative (Frobenius) errors allowed on the covariances of q, q' and u.
struct Tolerance {
    position: f64,
    velocity: f64,
    input: f64,
}

fn compare(name: &str, feedback: &Feedback, tolerance: Tolerance) {
    let (plant, h) = (dip(), 1e-3);
    let noise = SensorNoise { position_power: 1e-9, velocity_power: 1e-9, sample_time_s: h };
    let predicted = covariance(&plant, feedback, &noise, h / 2.0).expect("stable loop");
    let exact = exact_digital(&plant, feedback, &noise, h);
    let errors = [
        relative(&predicted.position, &exact.position),
        relative(&predicted.velocity, &exact.velocity),
        relative(&predicted.input, &exact.input),
    ];
    println!(
        "{name}: rms q {:.5e} (exact {:.5e}), q' {:.5e} ({:.5e}), u {:.5e} ({:.5e}); relative errors {errors:?}",
        predicted.position_rms()[0],
        exact.position_rms()[0],
        predicted.velocity_rms()[0],
        exact.velocity_rms()[0],
        predicted.input_rms()[0],
        exact.input_rms()[0]
    );
    let allowed = [tolerance.position, tolerance.velocity, tolerance.input];
    assert!(errors.iter().zip(allowed).all(|(e, a)| *e < a), "{name}: errors {errors:?}, allowed {allowed:?}");
}

#[test]
fn sampled_pdp_matches_the_exact_digital_model() {
    compare("PDP", &pdp_paper(), Tolerance { position: 1e-4, velocity: 2e-3, input: 1e-4 });
}

#[test]
fn sampled_lqr_matches_the_exact_digital_model() {
    compare("LQR", &Feedback::lqr(&lqr_gain()), Tolerance { position: 1e-4, velocity: 1e-2, input: 1e-2 });
}

/// Differencing drives the plant with noise up to the Nyquist frequency,
/// where half a tick of delay is no model of the hold: the velocity
/// covariance comes out 33% low (it is not a figure the benchmark uses),
/// while positions and inputs stay within 0.2%.
#[test]
fn sampled_differenced_lqr_matches_the_exact_digital_model() {
    let differenced = Feedback::lqr_differenced(&lqr_gain(), 1e-3);
    compare("LQR, differenced", &differenced, Tolerance { position: 1e-3, velocity: 0.4, input: 2e-3 });
}

#[test]
fn an_unstable_loop_has_no_steady_state() {
    let noise = SensorNoise { position_power: 1e-9, velocity_power: 0.0, sample_time_s: 1e-3 };
    let zero = Feedback::pdp(&DMatrix::zeros(1, 2), &DMatrix::zeros(1, 2), 0.1);
    assert!(
        matches!(covariance(&dip(), &zero, &noise, 0.5e-3), Err(NoiseError::Unstable { abscissa }) if abscissa > 0.0)
    );
    let bad = SensorNoise { sample_time_s: 0.0, ..noise };
    assert_eq!(covariance(&dip(), &pdp_paper(), &bad, 0.5e-3), Err(NoiseError::SampleTime(0.0)));
    let late = covariance(&dip(), &pdp_paper(), &noise, -1.0);
    assert_eq!(late, Err(NoiseError::InputDelay(-1.0)));
}
