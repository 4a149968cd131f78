//! The under-actuated PDP design of §3.2 assembled: step 1, step 2, the
//! critical delays (Eqs. 37-42) and the stable delay interval, and the
//! choice of tau (Fig. 6).

use models::LinearPlant;
use nalgebra::DMatrix;

use crate::closed_loop::DelayedSecondOrder;
use crate::critical::{CriticalError, Crossing, critical_delays, stable_intervals};
use crate::spectrum::{SpectrumError, SpectrumOptions, rightmost};
use crate::sweep::{SweepError, SweepOptions, best_tau};
use crate::under::sensitivity::{Sensitivity, first_violation, sensitivities};
use crate::under::step1::{PositionFeedback, Step1Error, position_feedback};

/// The delayed closed loop of §3.2, `u = -Kp q - Kdp [q - q(t - tau)]`, in the
/// canonical law `u = -P q - D q(t - tau)`: `P = Kp + Kdp`, `D = -Kdp` (Eq. 28).
pub fn closed_loop(plant: &LinearPlant, kp: &DMatrix<f64>, kdp: &DMatrix<f64>, tau: f64) -> DelayedSecondOrder {
    DelayedSecondOrder::pdp(plant, &(kp + kdp), &-kdp, tau)
}

/// How to choose the delay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TauChoice {
    /// This delay.
    Given(f64),
    /// The delay of the first stable interval that minimizes the abscissa.
    Best,
}

/// An under-actuated PDP design.
#[derive(Debug, Clone, PartialEq)]
pub struct UnderActuatedDesign {
    /// Step 1.
    pub step1: PositionFeedback,
    /// Step 2's inequalities, one per step-1 eigenvalue.
    pub sensitivity: Vec<Sensitivity>,
    /// Kdp (m x n).
    pub kdp: DMatrix<f64>,
    /// The first inequality Kdp violates, if any.
    pub violation: Option<(usize, f64)>,
    /// Every crossing of the imaginary axis for `0 < tau <= tau_max`.
    pub critical_delays: Vec<Crossing>,
    /// The delays in `(0, tau_max]` where the loop is asymptotically stable.
    pub stable_intervals: Vec<(f64, f64)>,
    /// The delay, s.
    pub tau: f64,
    /// The spectral abscissa at that delay.
    pub abscissa: f64,
    /// False when the spectrum at that delay is beyond what the engine
    /// resolves (a delay far beyond the plant's time scale puts more roots
    /// right of the imaginary axis's neighbourhood than its collocation
    /// limit holds): the abscissa is then no verdict.
    pub resolved: bool,
    /// With [`TauChoice::Best`], the best delay of the first stable
    /// interval and its abscissa (`tau` and `abscissa` until a caller moves
    /// the design to another delay with [`UnderActuatedDesign::at_delay`]).
    pub best: Option<(f64, f64)>,
}

impl UnderActuatedDesign {
    /// The stable interval that holds `tau`, if any.
    pub fn interval_of_tau(&self) -> Option<(f64, f64)> {
        self.stable_intervals.iter().copied().find(|(lo, hi)| *lo < self.tau && self.tau <= *hi)
    }

    /// The same design at another delay (a best delay rounded to the tick
    /// grid, say): steps 1 and 2, the critical delays and the stable
    /// intervals do not depend on it; only the abscissa is computed again.
    pub fn at_delay(
        &self,
        plant: &LinearPlant,
        tau: f64,
        options: &SpectrumOptions,
    ) -> Result<Self, UnderActuatedError> {
        let spectrum = rightmost(&closed_loop(plant, &self.step1.kp, &self.kdp, tau), 0.0, options)?;
        Ok(Self { tau, abscissa: spectrum.abscissa(), resolved: spectrum.resolved, ..self.clone() })
    }
}

/// Why the design failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnderActuatedError {
    /// Step 1 failed.
    #[error(transparent)]
    Step1(#[from] Step1Error),
    /// Kdp has the wrong shape.
    #[error("Kdp has {given} entries but the plant needs {want} (m x n)")]
    KdpShape {
        /// Entries given.
        given: usize,
        /// m n.
        want: usize,
    },
    /// No stable delay to choose from.
    #[error("no delay in (0, {tau_max}] makes the loop asymptotically stable")]
    NoStableDelay {
        /// The search limit.
        tau_max: f64,
    },
    /// Critical delays failed.
    #[error(transparent)]
    Critical(#[from] CriticalError),
    /// The tau choice failed.
    #[error(transparent)]
    Sweep(#[from] SweepError),
    /// The spectrum failed.
    #[error(transparent)]
    Spectrum(#[from] SpectrumError),
}

/// Designs §3.2's PDP feedback: step 1 with weights `q`, `r`; the given
/// `kdp` (row-major, m x n); the delay by `tau`, searching `(0, tau_max]`.
pub fn design_under(
    plant: &LinearPlant,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    kdp: &[f64],
    tau: TauChoice,
    tau_max: f64,
    options: &SpectrumOptions,
) -> Result<UnderActuatedDesign, UnderActuatedError> {
    let (n, m) = plant.input.shape();
    if kdp.len() != n * m {
        return Err(UnderActuatedError::KdpShape { given: kdp.len(), want: n * m });
    }
    let kdp = DMatrix::from_row_slice(m, n, kdp);
    let step1 = position_feedback(plant, q, r)?;
    let sensitivity = sensitivities(plant, &step1.eigenpairs);
    let violation = first_violation(&sensitivity, &kdp);
    let system = closed_loop(plant, &step1.kp, &kdp, 0.0);
    let critical = critical_delays(&system, tau_max)?;
    let intervals = stable_intervals(&system, &critical, tau_max, options)?;
    let (tau, abscissa, resolved, best) = match tau {
        TauChoice::Given(t) => {
            let spectrum = rightmost(&closed_loop(plant, &step1.kp, &kdp, t), 0.0, options)?;
            (t, spectrum.abscissa(), spectrum.resolved, None)
        }
        TauChoice::Best => {
            let &(lo, hi) = intervals.first().ok_or(UnderActuatedError::NoStableDelay { tau_max })?;
            let best = best_tau(&system, lo, hi, &SweepOptions { spectrum: *options, ..SweepOptions::default() })?;
            (best.0, best.1, true, Some(best))
        }
    };
    Ok(UnderActuatedDesign {
        step1,
        sensitivity,
        kdp,
        violation,
        critical_delays: critical,
        stable_intervals: intervals,
        tau,
        abscissa,
        resolved,
        best,
    })
}
