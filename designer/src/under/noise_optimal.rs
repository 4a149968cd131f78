//! Beyond the paper: a PDP designed for sensor noise. `Kdp` (inside the
//! cone of Eq. 36) and the delay chosen together to minimize the predicted
//! angle mean square `tr Σ_q` under band-limited position noise, subject to
//! a decay margin: the spectral abscissa of the delayed closed loop at most
//! `-margin`. The paper designs for decay alone (§4.2); its Fig. 8 then
//! shows the noise.
//!
//! The search (Nelder-Mead on `(vec(Kdp), ln tau)`, as [`super::optimize`])
//! scores each point exactly on the sampled loop the stack runs
//! ([`crate::sampled`], the delay rounded to whole ticks: a Stein equation,
//! faster here than the frequency integral); then Kdp is searched again at
//! the best delay. The RMS scales as `sqrt(P)`, so the design does not
//! depend on the noise power.

use models::LinearPlant;
use nalgebra::DMatrix;

use crate::noise::{Covariance, SensorNoise};
use crate::position_only::angle_mean_square;
use crate::sampled::{DigitalController, SampledError, SampledLoop};
use crate::spectrum::{SpectrumOptions, rightmost};
use crate::under::design::closed_loop;
use crate::under::optimize::nelder_mead;
use crate::under::sensitivity::{Sensitivity, first_violation};

/// The noise-optimal design.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseOptimized {
    /// Kdp (m x n).
    pub kdp: DMatrix<f64>,
    /// tau, s (whole ticks).
    pub tau: f64,
    /// The delayed closed loop's spectral abscissa.
    pub abscissa: f64,
    /// The exact sampled loop's covariance at the noise asked for.
    pub covariance: Covariance,
    /// Points scored.
    pub evaluations: usize,
}

/// Why no noise-optimal design was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoiseOptimalError {
    /// The starting design does not meet the margin.
    #[error(
        "the starting design's abscissa {abscissa:.4} 1/s does not meet the decay margin (at most {bound:.4}): lower --decay-margin"
    )]
    StartTooSlow {
        /// The start's abscissa.
        abscissa: f64,
        /// `-margin`.
        bound: f64,
    },
    /// The exact score of the result failed.
    #[error(transparent)]
    Sampled(#[from] SampledError),
}

/// Minimizes `tr Σ_q` over `Kdp` (in the cone of `sensitivity`) and `tau`
/// in `(0, tau_max]` with the abscissa at most `-margin`, from `(kdp0,
/// tau0)`, for a controller at `rate_hz` under `noise`.
#[allow(clippy::too_many_arguments)]
pub fn optimize_noise(
    plant: &LinearPlant,
    kp: &DMatrix<f64>,
    sensitivity: &[Sensitivity],
    kdp0: &DMatrix<f64>,
    tau0: f64,
    tau_max: f64,
    rate_hz: f64,
    noise: &SensorNoise,
    margin: f64,
) -> Result<NoiseOptimized, NoiseOptimalError> {
    let (m, n) = kdp0.shape();
    let h = 1.0 / rate_hz;
    let options = SpectrumOptions::default();
    let abscissa = |kdp: &DMatrix<f64>, tau: f64| {
        closed_loop(plant, kp, kdp, tau)
            .to_dde()
            .ok()
            .and_then(|d| rightmost(&d, 0.0, &options).ok())
            .map(|s| s.abscissa())
    };
    let start_abscissa = abscissa(kdp0, tau0).unwrap_or(f64::INFINITY);
    if !(start_abscissa <= -margin) {
        return Err(NoiseOptimalError::StartTooSlow { abscissa: start_abscissa, bound: -margin });
    }
    let taps = |tau: f64| (tau * rate_hz).round().max(1.0) as usize;
    let sampled = |kdp: &DMatrix<f64>, taps: usize| {
        let controller = DigitalController::pdp(&(kp + kdp), &-kdp, taps);
        SampledLoop::new(plant, &controller, rate_hz, 0.0)?.covariance(noise)
    };
    let mut evaluations = 0;
    let mut objective = |x: &[f64]| -> f64 {
        let kdp = DMatrix::from_row_slice(m, n, &x[..m * n]);
        let tau = x[m * n].exp();
        if tau > tau_max || first_violation(sensitivity, &kdp).is_some() {
            return f64::INFINITY;
        }
        evaluations += 1;
        let tau = taps(tau) as f64 * h;
        if !abscissa(&kdp, tau).is_some_and(|a| a <= -margin) {
            return f64::INFINITY;
        }
        sampled(&kdp, taps(tau)).map_or(f64::INFINITY, |c| angle_mean_square(&c))
    };
    let start: Vec<f64> =
        kdp0.row_iter().flat_map(|r| r.iter().copied().collect::<Vec<_>>()).chain([tau0.ln()]).collect();
    let mut best = (start.clone(), objective(&start));
    for scale in [1.0, 0.7] {
        let x0: Vec<f64> = start.iter().enumerate().map(|(i, v)| if i < m * n { v * scale } else { *v }).collect();
        let candidate = nelder_mead(&mut objective, &x0, 100);
        if candidate.1 < best.1 {
            best = candidate;
        }
    }
    // Kdp again at the best delay (the delay moves in whole ticks, which
    // leaves the simplex little to go on in that direction).
    let tau = taps(best.0[m * n].exp()) as f64 * h;
    let mut at_tau = |k: &[f64]| {
        let mut full = k.to_vec();
        full.push(tau.ln());
        objective(&full)
    };
    let (k, score) = nelder_mead(&mut at_tau, &best.0[..m * n], 100);
    let kdp = DMatrix::from_row_slice(m, n, if score < best.1 { &k } else { &best.0[..m * n] });
    let covariance = sampled(&kdp, taps(tau))?;
    let abscissa = abscissa(&kdp, tau).unwrap_or(f64::NAN);
    Ok(NoiseOptimized { kdp, tau, abscissa, covariance, evaluations })
}
