//! The controllers PDP competes with when only positions are measured
//! (DESIGN.md, "Controllers that see positions only"; the paper's
//! conclusion says PDP needs no state estimator, so the estimator is the
//! competitor): the LQR gain on the state estimated by a first-order
//! filtered derivative, or by a steady-state discrete Kalman filter at the
//! tick rate (LQG).
//!
//! **Kalman filter.** The plant over one tick under a zero-order hold,
//! `x_{k+1} = Φ x_k + Γ u_k + w_k`, measured as `y_k = [I 0] x_k + v_k`.
//! The measurement noise is noise-proc's: each sample of variance `P / h`
//! (power P held for one tick). The process noise is the design knob: a
//! white force of power W on each input, `x' = A x + B (u + d)`, whose
//! covariance over a tick is `Q_w = ∫_0^h e^{As} B W Bᵀ e^{Aᵀs} ds` (Van
//! Loan's block exponential). The stack has no process noise, so W trades
//! trust in the model (small W: a slow filter) against trust in the noisy
//! positions. The predicted covariance solves the filter's DARE (the dual
//! of [`crate::dare`]), and the measurement update's gain is
//! `L = P̄ Cᵀ (C P̄ Cᵀ + R)⁻¹`.
//!
//! **Tuning.** [`tune_log`] minimizes a scalar objective of one positive
//! knob (the filter's time constant, W) by golden-section search on its
//! logarithm: the predicted angle RMS of the sampled loop
//! ([`crate::sampled`]) at the noise the stack injects.

use models::LinearPlant;
use nalgebra::DMatrix;

use crate::dare::{DareError, dare};
use crate::noise::{Covariance, SensorNoise};
use crate::sampled::{DigitalController, Hold, LoopTiming, SampledError, SampledLoop};
use crate::under::step1::first_order_plant;

/// A steady-state Kalman filter at one tick rate.
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanDesign {
    /// The rate, Hz.
    pub rate_hz: f64,
    /// Φ, 2n x 2n.
    pub transition: DMatrix<f64>,
    /// Γ, 2n x m.
    pub input: DMatrix<f64>,
    /// L, 2n x n.
    pub gain: DMatrix<f64>,
    /// The predicted (a priori) error covariance P̄.
    pub predicted_covariance: DMatrix<f64>,
}

/// Why no filter could be designed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KalmanError {
    /// The noise powers are not usable.
    #[error("{0}")]
    Noise(String),
    /// The plant's discretization failed.
    #[error(transparent)]
    Sampled(#[from] SampledError),
    /// The filter's Riccati equation has no stabilizing solution.
    #[error(transparent)]
    Dare(#[from] DareError),
}

/// The process noise covariance over a tick of `h` s of a white force of
/// power `w` on each input (Van Loan).
pub fn process_noise(plant: &LinearPlant, h: f64, w: f64) -> Result<DMatrix<f64>, SampledError> {
    let n = plant.dof();
    let (a, b) = first_order_plant(plant).ok_or(SampledError::SingularMass)?;
    let mut block = DMatrix::zeros(4 * n, 4 * n);
    block.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&-&a);
    block.view_mut((0, 2 * n), (2 * n, 2 * n)).copy_from(&(&b * b.transpose() * w));
    block.view_mut((2 * n, 2 * n), (2 * n, 2 * n)).copy_from(&a.transpose());
    let e = (block * h).exp();
    let q = e.view((2 * n, 2 * n), (2 * n, 2 * n)).transpose() * e.view((0, 2 * n), (2 * n, 2 * n));
    Ok((&q + q.transpose()) / 2.0)
}

/// The steady-state Kalman filter of `plant` at `rate_hz` for position
/// noise of power `position_power` (> 0) and process noise of power
/// `process_power` (>= 0) on each input.
pub fn kalman(
    plant: &LinearPlant,
    rate_hz: f64,
    position_power: f64,
    process_power: f64,
) -> Result<KalmanDesign, KalmanError> {
    if !(position_power.is_finite() && position_power > 0.0) {
        return Err(KalmanError::Noise(format!(
            "position noise power {position_power}: a Kalman filter needs a noise power > 0"
        )));
    }
    if !(process_power.is_finite() && process_power >= 0.0) {
        return Err(KalmanError::Noise(format!("process noise power {process_power}: must be >= 0")));
    }
    let n = plant.dof();
    let h = 1.0 / rate_hz;
    let hold = Hold::new(plant, h, 0.0)?;
    let q_w = process_noise(plant, h, process_power)?;
    let c = DMatrix::<f64>::identity(n, 2 * n);
    let r = DMatrix::<f64>::identity(n, n) * (position_power / h);
    // The filter's DARE is the control DARE of (Φᵀ, Cᵀ).
    let predicted = dare(&hold.phi.transpose(), &c.transpose(), &q_w, &r)?;
    let innovation = &c * &predicted * c.transpose() + &r;
    let gain = innovation
        .lu()
        .solve(&(&c * &predicted))
        .map(|g| g.transpose())
        .ok_or_else(|| KalmanError::Noise("singular innovation covariance".into()))?;
    Ok(KalmanDesign { rate_hz, transition: hold.phi, input: hold.late, gain, predicted_covariance: predicted })
}

/// The knob `x` in `[lo, hi]` (both > 0) that minimizes `f` (a non-finite
/// value is worse than any other), by golden-section search on `ln x` to a
/// relative width of `rel`; returns `(x, f(x))`.
pub fn tune_log(f: &mut dyn FnMut(f64) -> f64, lo: f64, hi: f64, rel: f64) -> (f64, f64) {
    let score = |v: f64| if v.is_finite() { v } else { f64::INFINITY };
    // A coarse scan first, so that a non-convex objective starts in the
    // right valley.
    let (a, b) = (lo.ln(), hi.ln());
    let points = 25;
    let grid: Vec<(f64, f64)> = (0..points)
        .map(|i| {
            let t = a + (b - a) * i as f64 / (points - 1) as f64;
            (t, score(f(t.exp())))
        })
        .collect();
    let best = (0..points).min_by(|&i, &j| grid[i].1.total_cmp(&grid[j].1)).unwrap_or(0);
    let (mut lo_t, mut hi_t) = (grid[best.saturating_sub(1)].0, grid[(best + 1).min(points - 1)].0);
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (hi_t - ratio * (hi_t - lo_t), lo_t + ratio * (hi_t - lo_t));
    let (mut f1, mut f2) = (score(f(x1.exp())), score(f(x2.exp())));
    while hi_t - lo_t > rel {
        if f1 <= f2 {
            hi_t = x2;
            (x2, f2) = (x1, f1);
            x1 = hi_t - ratio * (hi_t - lo_t);
            f1 = score(f(x1.exp()));
        } else {
            lo_t = x1;
            (x1, f1) = (x2, f2);
            x2 = lo_t + ratio * (hi_t - lo_t);
            f2 = score(f(x2.exp()));
        }
    }
    let candidates = [(x1, f1), (x2, f2), grid[best]];
    let (t, v) = candidates.into_iter().min_by(|p, q| p.1.total_cmp(&q.1)).unwrap_or(grid[best]);
    (t.exp(), v)
}

/// The objective of the tuning: `tr Σ_q`, the mean square of the angles
/// (coordinates) summed.
pub fn angle_mean_square(c: &Covariance) -> f64 {
    c.position.trace()
}

/// Where a tuning evaluates its loops: rate, noise, timing.
#[derive(Debug, Clone, PartialEq)]
pub struct Conditions {
    /// The tick rate, Hz.
    pub rate_hz: f64,
    /// The sensor noise (sampled once per tick).
    pub noise: SensorNoise,
    /// When the commands arrive.
    pub timing: LoopTiming,
}

/// The steady-state covariance of `plant` under `controller` in `at`, or
/// `None` if unstable.
fn predicted(plant: &LinearPlant, controller: &DigitalController, at: &Conditions) -> Option<Covariance> {
    SampledLoop::with_timing(plant, controller, at.rate_hz, &at.timing).ok()?.covariance(&at.noise).ok()
}

/// A tuned estimator: its knob, and the covariance it gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuned {
    /// The knob's value (a time constant, s; a process noise power).
    pub knob: f64,
    /// The predicted covariance there.
    pub covariance: Covariance,
}

/// Why no estimator could be tuned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TuneError {
    /// No value of the knob in its range gives a stable loop.
    #[error("no {knob} from {lo:e} to {hi:e} gives a stable sampled loop at {rate_hz} Hz")]
    NoStableLoop {
        /// The knob's name.
        knob: &'static str,
        /// The range searched.
        lo: f64,
        /// See `lo`.
        hi: f64,
        /// The rate.
        rate_hz: f64,
    },
    /// The filter could not be designed.
    #[error(transparent)]
    Kalman(#[from] KalmanError),
}

/// Filter time constants searched, s.
pub const FILTER_RANGE: (f64, f64) = (1e-6, 10.0);
/// Process noise powers searched.
pub const PROCESS_NOISE_RANGE: (f64, f64) = (1e-14, 1e8);

/// The time constant of the filtered derivative for the LQR gain `k` that
/// minimizes the predicted angle mean square in `at`.
pub fn tune_filter(plant: &LinearPlant, k: &DMatrix<f64>, at: &Conditions) -> Result<Tuned, TuneError> {
    let (h, rate_hz) = (1.0 / at.rate_hz, at.rate_hz);
    let score = |t: f64| predicted(plant, &DigitalController::lqr_filtered(k, h, t), at);
    let (lo, hi) = FILTER_RANGE;
    let (t, _) = tune_log(&mut |t| score(t).map_or(f64::INFINITY, |c| angle_mean_square(&c)), lo, hi, 1e-4);
    let covariance = score(t).ok_or(TuneError::NoStableLoop { knob: "filter time constant", lo, hi, rate_hz })?;
    Ok(Tuned { knob: t, covariance })
}

/// The LQG of the LQR gain `k`: the Kalman filter at the rate of `at` for
/// its position noise, with the process noise power `process_power`, or
/// (`None`) the one that minimizes the predicted angle mean square in `at`.
pub fn tune_kalman(
    plant: &LinearPlant,
    k: &DMatrix<f64>,
    at: &Conditions,
    process_power: Option<f64>,
) -> Result<(KalmanDesign, Tuned), TuneError> {
    let rate_hz = at.rate_hz;
    let design = |w: f64| kalman(plant, rate_hz, at.noise.position_power, w);
    let score = |w: f64| {
        let f = design(w).ok()?;
        predicted(plant, &DigitalController::lqg(k, &f.transition, &f.input, &f.gain), at)
    };
    let (lo, hi) = PROCESS_NOISE_RANGE;
    let w = match process_power {
        Some(w) => w,
        None => tune_log(&mut |w| score(w).map_or(f64::INFINITY, |c| angle_mean_square(&c)), lo, hi, 1e-3).0,
    };
    let filter = design(w)?;
    let covariance = score(w).ok_or(TuneError::NoStableLoop { knob: "process noise power", lo: w, hi: w, rate_hz })?;
    Ok((filter, Tuned { knob: w, covariance }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn double_integrator() -> LinearPlant {
        let one = DMatrix::from_element(1, 1, 1.0);
        LinearPlant { mass: one.clone(), damping: DMatrix::zeros(1, 1), stiffness: DMatrix::zeros(1, 1), input: one }
    }

    /// For q'' = d (white, power W): `Q_w = W [[h³/3, h²/2], [h²/2, h]]`.
    #[test]
    fn process_noise_of_a_double_integrator_in_closed_form() {
        let (h, w) = (0.01, 3.0);
        let q = process_noise(&double_integrator(), h, w).expect("M = 1");
        let want = DMatrix::from_row_slice(2, 2, &[h * h * h / 3.0, h * h / 2.0, h * h / 2.0, h]) * w;
        assert!((&q - &want).norm() < 1e-12 * want.norm(), "{q} vs {want}");
    }

    /// The filter's gain makes the error dynamics `(I - L C) Φ` stable and
    /// its covariance solves the DARE; without process noise a stable
    /// model is trusted completely, with much of it the filter follows
    /// the measurement (L's position entry near 1).
    #[test]
    fn kalman_filter_is_stable_and_trades_model_against_measurement() {
        let plant = double_integrator();
        let slow = kalman(&plant, 100.0, 1e-6, 1e-6).expect("design");
        let fast = kalman(&plant, 100.0, 1e-6, 1e3).expect("design");
        for k in [&slow, &fast] {
            let c = DMatrix::<f64>::identity(1, 2);
            let error = (DMatrix::identity(2, 2) - &k.gain * &c) * &k.transition;
            let radius = error.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(radius < 1.0, "{radius}");
        }
        assert!(slow.gain[(0, 0)] < 0.2 && fast.gain[(0, 0)] > 0.9, "{} {}", slow.gain, fast.gain);
        assert!(matches!(kalman(&plant, 100.0, 0.0, 1.0), Err(KalmanError::Noise(_))));
    }

    #[test]
    fn golden_section_finds_the_minimum_of_a_log_parabola() {
        let mut calls = 0;
        let mut f = |x: f64| {
            calls += 1;
            let t = (x / 0.0123).ln();
            if x > 5.0 { f64::NAN } else { t * t + 2.0 }
        };
        let (x, v) = tune_log(&mut f, 1e-6, 10.0, 1e-6);
        assert!((x / 0.0123 - 1.0).abs() < 1e-5 && (v - 2.0).abs() < 1e-9, "{x} {v}");
        assert!(calls < 80, "{calls}");
    }
}
