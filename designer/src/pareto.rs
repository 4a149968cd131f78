//! Decay against noise: for each family of controllers, its decay rate
//! (`-ln(ρ) · rate` of the sampled loop) beside its predicted angle RMS
//! under position noise, as its knob moves: the noise-optimal PDP as its
//! decay margin grows ([`crate::under::noise_optimal`]), LQR on a filtered
//! derivative as its time constant grows, LQG as its process noise grows.
//! A controller is worth considering where no other is both faster and
//! quieter: the lower right edge of the picture.

use models::LinearPlant;
use nalgebra::DMatrix;

use crate::noise::SensorNoise;
use crate::position_only::{Conditions, angle_mean_square, kalman};
use crate::sampled::{DigitalController, SampledLoop};

/// One controller of a family.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ParetoPoint {
    /// The knob's value.
    pub knob: f64,
    /// `-ln(ρ) · rate`, 1/s (positive when stable).
    pub decay_rate: f64,
    /// The predicted RMS of the angle vector, `sqrt(tr Σ_q)`.
    pub angle_rms: f64,
    /// The predicted RMS of each input.
    pub input_rms: Vec<f64>,
}

/// The point of `controller` in `at`, or `None` if its loop has no steady state.
pub fn point(plant: &LinearPlant, controller: &DigitalController, at: &Conditions, knob: f64) -> Option<ParetoPoint> {
    let l = SampledLoop::with_timing(plant, controller, at.rate_hz, &at.timing).ok()?;
    let decay_rate = -l.stability().ok()?.decay_rate;
    let c = l.covariance(&at.noise).ok()?;
    Some(ParetoPoint { knob, decay_rate, angle_rms: angle_mean_square(&c).sqrt(), input_rms: c.input_rms() })
}

/// `points` values from `lo` to `hi`, evenly spaced in the logarithm.
pub fn log_grid(lo: f64, hi: f64, points: usize) -> Vec<f64> {
    (0..points).map(|i| (lo.ln() + (hi / lo).ln() * i as f64 / (points - 1).max(1) as f64).exp()).collect()
}

/// LQR (gain `k`) on a filtered derivative, for each time constant in `taus`.
pub fn filtered_family(plant: &LinearPlant, k: &DMatrix<f64>, at: &Conditions, taus: &[f64]) -> Vec<ParetoPoint> {
    let h = 1.0 / at.rate_hz;
    taus.iter().filter_map(|&t| point(plant, &DigitalController::lqr_filtered(k, h, t), at, t)).collect()
}

/// LQG (gain `k`) for each process noise power in `powers`.
pub fn kalman_family(plant: &LinearPlant, k: &DMatrix<f64>, at: &Conditions, powers: &[f64]) -> Vec<ParetoPoint> {
    powers
        .iter()
        .filter_map(|&w| {
            let f = kalman(plant, at.rate_hz, at.noise.position_power, w).ok()?;
            point(plant, &DigitalController::lqg(k, &f.transition, &f.input, &f.gain), at, w)
        })
        .collect()
}

/// The noise of `at` as the study's: `noise` on positions, once per tick.
pub fn conditions(
    rate_hz: f64,
    position_power: f64,
    velocity_power: f64,
    timing: crate::sampled::LoopTiming,
) -> Conditions {
    Conditions { rate_hz, noise: SensorNoise { position_power, velocity_power, sample_time_s: 1.0 / rate_hz }, timing }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampled::LoopTiming;

    /// A double integrator under LQR on a filtered derivative: as the time
    /// constant goes to 0 the family ends at the backward difference, and a
    /// slower filter lets less noise through to the input.
    #[test]
    fn a_filtered_family_ends_at_the_difference_and_filters_the_input() {
        let one = DMatrix::from_element(1, 1, 1.0);
        let plant = LinearPlant {
            mass: one.clone(),
            damping: DMatrix::zeros(1, 1),
            stiffness: DMatrix::zeros(1, 1),
            input: one,
        };
        let k = DMatrix::from_row_slice(1, 2, &[1.0, 1.4]);
        let at = conditions(100.0, 1e-6, 0.0, LoopTiming::constant(0.0));
        let family = filtered_family(&plant, &k, &at, &log_grid(1e-7, 0.3, 9));
        assert_eq!(family.len(), 9);
        let difference = point(&plant, &DigitalController::lqr_difference(&k, 0.01), &at, 0.0).expect("stable");
        let first = &family[0];
        assert!((first.decay_rate / difference.decay_rate - 1.0).abs() < 1e-6, "{first:?} {difference:?}");
        assert!((first.angle_rms / difference.angle_rms - 1.0).abs() < 1e-6, "{first:?} {difference:?}");
        assert!(family.windows(2).all(|w| w[1].input_rms[0] <= w[0].input_rms[0] * (1.0 + 1e-9)), "{family:?}");
        assert!((log_grid(1.0, 100.0, 3)[1] - 10.0).abs() < 1e-12);
    }
}
