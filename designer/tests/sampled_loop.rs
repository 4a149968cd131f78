//! The exact sampled loop (designer::sampled) against a second, independent
//! computation: the loop's impulse responses, run through the law the
//! stack runs (`wire::law::ControlLaw`, tick by tick) and the linearized
//! plant integrated by fine RK4 steps between the instants the input
//! switches. The stationary covariance is `Σ_j w_j Σ_k h_k^j h_k^jᵀ` over
//! the noise channels j. For every law: PDP, LQR on a velocity sensor,
//! LQR differenced, LQR with a filtered derivative, LQG.
//!
//! Then the same loops against the frequency integral with the hold as
//! half a tick of delay (designer::noise, accurate to O(h²)), and the
//! jump-linear second moment with dropped commands against a Monte Carlo
//! run of the law.

use std::path::{Path, PathBuf};

use designer::noise::{Covariance, Feedback, SensorNoise, covariance};
use designer::position_only::kalman;
use designer::sampled::{DigitalController, LoopTiming, SampledLoop, VelocitySource};
use models::LinearPlant;
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wire::law::{ControlLaw, DelayRounding};
use wire::{ControllerFile, FilteredDerivative, KalmanFilter, LqrLaw};

/// A standard normal sample by Box-Muller.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random::<f64>());
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

const RATE: f64 = 1000.0;

fn root() -> PathBuf {
    Path::new(&std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")).join("..")
}

fn dip() -> LinearPlant {
    models::Plant::from_file(&wire::PlantFile::load(&root().join("plants/dip-cart.toml")).expect("plant")).linearize()
}

fn controller(name: &str) -> ControllerFile {
    ControllerFile::load(&root().join("controllers").join(name)).expect("controller file")
}

fn lqr_gain() -> Vec<Vec<f64>> {
    controller("dip-cart-lqr.toml").lqr.expect("lqr").state_gain
}

fn with_lqr(law: LqrLaw) -> ControllerFile {
    ControllerFile { lqr: Some(law), ..controller("dip-cart-lqr.toml") }
}

fn filtered(time_constant_s: f64) -> ControllerFile {
    with_lqr(LqrLaw {
        filtered_derivative: Some(FilteredDerivative { time_constant_s }),
        ..LqrLaw::with_sensor(lqr_gain())
    })
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn lqg(process_power: f64) -> ControllerFile {
    let k = kalman(&dip(), RATE, 1e-10, process_power).expect("Kalman filter");
    with_lqr(LqrLaw {
        kalman: Some(KalmanFilter {
            rate_hz: RATE,
            transition: rows(&k.transition),
            input: rows(&k.input),
            gain: rows(&k.gain),
            position_noise_power: Some(1e-10),
            process_noise_power: Some(process_power),
        }),
        ..LqrLaw::with_sensor(lqr_gain())
    })
}

/// `x' = A x + B u` of the linearized plant.
fn first_order(plant: &LinearPlant) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = plant.dof();
    let lu = plant.mass.clone().lu();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_diagonal(1.0);
    a.view_mut((n, 0), (n, n)).copy_from(&-lu.solve(&plant.stiffness).expect("M"));
    a.view_mut((n, n), (n, n)).copy_from(&-lu.solve(&plant.damping).expect("M"));
    let mut b = DMatrix::zeros(2 * n, plant.inputs());
    b.view_mut((n, 0), (n, plant.inputs())).copy_from(&lu.solve(&plant.input).expect("M"));
    (a, b)
}

/// RK4 over `t` s in `steps` steps with the input `u` held.
fn rk4(a: &DMatrix<f64>, b: &DMatrix<f64>, x: &mut DVector<f64>, u: &DVector<f64>, t: f64, steps: usize) {
    let h = t / steps as f64;
    let bu = b * u;
    let f = |x: &DVector<f64>| a * x + &bu;
    for _ in 0..steps {
        let k1 = f(x);
        let k2 = f(&(&*x + &k1 * (h / 2.0)));
        let k3 = f(&(&*x + &k2 * (h / 2.0)));
        let k4 = f(&(&*x + &k3 * h));
        *x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
}

/// The covariance from impulse responses of the loop run through the law
/// of `file` (differenced with `velocity`), commands switching `latency_s`
/// into each tick.
fn impulse_covariance(
    file: &ControllerFile,
    velocity: VelocitySource,
    noise: &SensorNoise,
    latency_s: f64,
) -> Covariance {
    let plant = dip();
    let (n, m) = (plant.dof(), plant.inputs());
    let (a, b) = first_order(&plant);
    let h = 1.0 / RATE;
    let fresh = || {
        let law = ControlLaw::new(file, RATE, DelayRounding::Refuse).expect("law");
        match velocity {
            VelocitySource::Sensor => law,
            VelocitySource::Difference => law.differencing().expect("plain LQR"),
        }
    };
    let reads_velocity = fresh().uses_velocity();
    let channels = if reads_velocity { 2 * n } else { n };
    let (mut sq, mut sv, mut su) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n), DMatrix::zeros(m, m));
    for j in 0..channels {
        let power = if j < n { noise.position_power } else { noise.velocity_power } / h;
        let mut law = fresh();
        let zero = vec![0.0; n];
        let mut u = vec![0.0; m];
        law.command(&zero, &zero, &mut u); // primes the law's history at rest
        let (mut x, mut held) = (DVector::zeros(2 * n), DVector::zeros(m));
        let mut quiet = 0;
        for k in 0..200_000 {
            let (mut y, mut v): (Vec<f64>, Vec<f64>) =
                (x.rows(0, n).iter().copied().collect(), x.rows(n, n).iter().copied().collect());
            if k == 0 {
                if j < n { y[j] += 1.0 } else { v[j - n] += 1.0 }
            }
            law.command(&y, &v, &mut u);
            let uk = DVector::from_column_slice(&u);
            sq += x.rows(0, n) * x.rows(0, n).transpose() * power;
            sv += x.rows(n, n) * x.rows(n, n).transpose() * power;
            su += &uk * uk.transpose() * power;
            if latency_s > 0.0 {
                rk4(&a, &b, &mut x, &held, latency_s, 8);
            }
            rk4(&a, &b, &mut x, &uk, h - latency_s, 16);
            held = uk;
            quiet = if x.norm() < 1e-14 && held.norm() < 1e-12 { quiet + 1 } else { 0 };
            if quiet > 500 {
                break;
            }
        }
    }
    Covariance { position: sq, velocity: sv, input: su }
}

fn sampled(file: &ControllerFile, velocity: VelocitySource, noise: &SensorNoise, latency_s: f64) -> Covariance {
    let c = DigitalController::of_file(file, RATE, velocity).expect("controller");
    SampledLoop::new(&dip(), &c, RATE, latency_s).expect("loop").covariance(noise).expect("stable")
}

fn relative(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

fn noise() -> SensorNoise {
    SensorNoise { position_power: 1e-10, velocity_power: 1e-10, sample_time_s: 1.0 / RATE }
}

fn check(name: &str, file: &ControllerFile, velocity: VelocitySource, latency_s: f64) {
    let exact = impulse_covariance(file, velocity, &noise(), latency_s);
    let got = sampled(file, velocity, &noise(), latency_s);
    let errors = [
        relative(&got.position, &exact.position),
        relative(&got.velocity, &exact.velocity),
        relative(&got.input, &exact.input),
    ];
    println!(
        "{name} (latency {latency_s} s): theta1 rms {:.6e} (impulse responses {:.6e}), u rms {:.6e} ({:.6e}); relative errors {errors:?}",
        got.position_rms()[0],
        exact.position_rms()[0],
        got.input_rms()[0],
        exact.input_rms()[0]
    );
    assert!(errors.iter().all(|e| *e < 1e-7), "{name}: {errors:?}");
}

#[test]
fn pdp_matches_its_impulse_responses() {
    check("PDP (paper)", &controller("dip-cart-pdp-paper.toml"), VelocitySource::Sensor, 0.0);
    check("PDP (paper)", &controller("dip-cart-pdp-paper.toml"), VelocitySource::Sensor, 3e-4);
}

#[test]
fn lqr_with_a_velocity_sensor_or_differences_matches_its_impulse_responses() {
    check("LQR, velocity sensor", &controller("dip-cart-lqr.toml"), VelocitySource::Sensor, 0.0);
    check("LQR, differenced", &controller("dip-cart-lqr.toml"), VelocitySource::Difference, 0.0);
    check("LQR, differenced", &controller("dip-cart-lqr.toml"), VelocitySource::Difference, 2e-4);
}

#[test]
fn filtered_derivative_and_lqg_match_their_impulse_responses() {
    check("LQR, filtered derivative", &filtered(0.004), VelocitySource::Sensor, 0.0);
    check("LQR, filtered derivative", &filtered(0.004), VelocitySource::Sensor, 3e-4);
    check("LQG", &lqg(1.0), VelocitySource::Sensor, 0.0);
    check("LQG", &lqg(1.0), VelocitySource::Sensor, 3e-4);
}

/// The hold as half a tick of delay (the frequency integral) is O(h²)
/// from the exact sampled loop: positions within 2e-4 for PDP and LQR.
#[test]
fn the_frequency_integral_is_within_its_hold_model_of_the_sampled_loop() {
    let plant = dip();
    let h = 1.0 / RATE;
    for (name, file, differenced, tol) in [
        ("PDP", controller("dip-cart-pdp-paper.toml"), None, 2e-4),
        ("LQR", controller("dip-cart-lqr.toml"), None, 2e-4),
        ("LQR, differenced", controller("dip-cart-lqr.toml"), Some(h), 2e-3),
    ] {
        let feedback = Feedback::of_controller(&file, differenced).expect("feedback");
        let integral = covariance(&plant, &feedback, &noise(), h / 2.0).expect("stable");
        let velocity = if differenced.is_some() { VelocitySource::Difference } else { VelocitySource::Sensor };
        let exact = sampled(&file, velocity, &noise(), 0.0);
        let e = relative(&integral.position, &exact.position);
        println!(
            "{name}: frequency integral theta1 {:.6e}, sampled {:.6e}: relative {e:.1e}",
            integral.position_rms()[0],
            exact.position_rms()[0]
        );
        assert!(e < tol, "{name}: {e}");
    }
}

/// Dropped commands: the jump-linear second moment against a Monte Carlo
/// run of the law on the exactly discretized plant (2e6 ticks; the
/// sampling error of a variance over that many ticks is a few percent).
#[test]
fn dropped_commands_match_a_monte_carlo_run() {
    let (plant, h, p) = (dip(), 1.0 / RATE, 0.01);
    let file = controller("dip-cart-lqr.toml");
    let c = DigitalController::of_file(&file, RATE, VelocitySource::Sensor).expect("controller");
    let timing = LoopTiming::with_misses(0.0, p);
    let predicted =
        SampledLoop::with_timing(&plant, &c, RATE, &timing).expect("loop").covariance(&noise()).expect("stable");
    let hold = designer::sampled::Hold::new(&plant, h, 0.0).expect("hold");
    let mut law = ControlLaw::new(&file, RATE, DelayRounding::Refuse).expect("law");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let sigma = (noise().position_power / h).sqrt();
    let (mut x, mut held, mut u) = (DVector::zeros(4), DVector::zeros(1), vec![0.0]);
    let (mut sum, mut count) = (0.0, 0.0);
    for k in 0..2_000_000 {
        let y: Vec<f64> = (0..2).map(|i| x[i] + sigma * normal(&mut rng)).collect();
        let v: Vec<f64> = (0..2).map(|i| x[2 + i] + sigma * normal(&mut rng)).collect();
        law.command(&y, &v, &mut u);
        if rng.random::<f64>() >= p {
            held = DVector::from_column_slice(&u);
        }
        x = &hold.phi * &x + &hold.late * &held;
        if k >= 10_000 {
            sum += x[0] * x[0];
            count += 1.0;
        }
    }
    let (measured, want) = ((sum / count).sqrt(), predicted.position_rms()[0]);
    let ideal = sampled(&file, VelocitySource::Sensor, &noise(), 0.0).position_rms()[0];
    println!(
        "LQR, 1% of commands dropped: theta1 rms predicted {want:.5e}, Monte Carlo {measured:.5e} (no drops {ideal:.5e})"
    );
    // Deterministic (seeded): 0.85% off, as the README says; the ideal
    // loop's figure, 1.9% off, would fail both checks.
    assert!((measured / want - 1.0).abs() < 0.0086, "{measured} vs {want}");
    assert!((measured / ideal - 1.0).abs() > 2.0 * (measured / want - 1.0).abs(), "the drops must show: {ideal}");
}
