//! The law a controller file denotes, executable at a fixed tick rate.
//!
//! This is part of the contract, so it lives next to the schema: the
//! designer's nonlinear check, `controller-proc` and the in-process reference
//! loop all evaluate a controller file through [`ControlLaw`], and so agree
//! bit for bit.
//!
//! - PDP, `u_k = -P q_k - D q_{k-N}` with `N = tau * rate` taps
//!   ([`delay_line`]; DESIGN.md, Timing).
//! - LQR, `u_k = -K x_k`, with `x_k = [q_k; q'_k]` read from the sensor, or
//!   estimated from the positions alone ([`estimate`]): a backward
//!   difference, a first-order filtered derivative, or a steady-state
//!   Kalman filter (LQG).
//!
//! Ticks whose sample never arrived ([`ControlLaw::lost`]) are ticks without
//! a measurement: the PDP delay line holds the last sample, so the delay
//! stays `N` ticks of time; a difference or a filter spans them; the Kalman
//! filter predicts through them.
//!
//! [`ControlLaw::command`] and [`ControlLaw::lost`] do not allocate.

mod delay_line;
pub mod estimate;

use crate::ControllerFile;
use delay_line::DelayLine;
use estimate::Estimator;

/// What to do with a delay that is not a whole number of ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DelayRounding {
    /// Refuse it ([`LawError::FractionalDelay`]).
    Refuse,
    /// Round to the nearest whole number of ticks (at least one).
    Nearest,
}

/// Why a controller file cannot run at a given rate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LawError {
    /// The delay is not a whole number of ticks.
    #[error("tau = {tau} s is {ticks} ticks at {rate_hz} Hz: not a whole number of ticks")]
    FractionalDelay {
        /// The delay, s.
        tau: f64,
        /// The rate, Hz.
        rate_hz: f64,
        /// `tau * rate`.
        ticks: f64,
    },
    /// The delay line would be longer than [`MAX_TAPS`].
    #[error("tau = {tau} s is {ticks} ticks at {rate_hz} Hz: the delay line holds at most {MAX_TAPS} ticks")]
    DelayTooLong {
        /// The delay, s.
        tau: f64,
        /// The rate, Hz.
        rate_hz: f64,
        /// `tau * rate`.
        ticks: f64,
    },
    /// A Kalman filter runs only at the rate it was designed for.
    #[error("the Kalman filter was designed for {designed_hz} Hz, not {rate_hz} Hz (design it again at this rate)")]
    RateMismatch {
        /// `lqr.kalman.rate_hz`.
        designed_hz: f64,
        /// The rate asked for.
        rate_hz: f64,
    },
    /// Differencing was asked of a law that does not read velocities.
    #[error("only an LQR law that reads a velocity sensor can difference positions instead (this one {0})")]
    NotDifferentiable(&'static str),
    /// The file has neither a `[pdp]` nor an `[lqr]` table.
    #[error("controller file has no law")]
    NoLaw,
}

/// The longest delay line, in ticks (1000 s at 1 kHz; 8 MB per
/// coordinate), so that a mistyped delay is refused rather than exhausting
/// memory.
pub const MAX_TAPS: usize = 1_000_000;

/// A controller file's law with its state (delay line or estimator).
#[derive(Debug, Clone)]
pub struct ControlLaw {
    dof: usize,
    inputs: usize,
    kind: Kind,
    saturation: Option<f64>,
}

#[derive(Debug, Clone)]
enum Kind {
    Pdp(DelayLine),
    /// K row-major (m x 2n), the state from `estimator`.
    Lqr {
        k: Vec<f64>,
        estimator: Estimator,
    },
}

impl ControlLaw {
    /// The law of `file` at `rate_hz` ticks per second.
    pub fn new(file: &ControllerFile, rate_hz: f64, rounding: DelayRounding) -> Result<Self, LawError> {
        let (n, m) = (file.dof, file.inputs);
        let kind = match (&file.pdp, &file.lqr) {
            (Some(pdp), _) => Kind::Pdp(DelayLine::new(pdp, n, rate_hz, rounding)?),
            (None, Some(lqr)) => {
                Kind::Lqr { k: lqr.state_gain.concat(), estimator: Estimator::new(lqr, n, m, rate_hz)? }
            }
            (None, None) => return Err(LawError::NoLaw),
        };
        Ok(Self { dof: n, inputs: m, kind, saturation: None })
    }

    /// The same LQR law with its velocities from backward differences of
    /// the positions over the ticks that passed, `(q_k - q_j) / ((k - j) h)`
    /// (zero at the first sample), instead of the sensor's.
    pub fn differencing(mut self) -> Result<Self, LawError> {
        match &mut self.kind {
            Kind::Lqr { estimator, .. } if estimator.reads_velocity() => {
                estimator.difference();
                Ok(self)
            }
            Kind::Lqr { .. } => Err(LawError::NotDifferentiable("estimates its state from the positions")),
            Kind::Pdp(_) => Err(LawError::NotDifferentiable("is PDP")),
        }
    }

    /// The same law with every input saturated to `[-limit, limit]` (the
    /// Kalman filter predicts with the saturated command it sent).
    pub fn saturating(mut self, limit: Option<f64>) -> Self {
        self.saturation = limit;
        self
    }

    /// Coordinates n.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Inputs m.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// The delay in ticks (PDP), `None` for LQR.
    pub fn taps(&self) -> Option<usize> {
        match &self.kind {
            Kind::Pdp(line) => Some(line.taps()),
            Kind::Lqr { .. } => None,
        }
    }

    /// Whether the law reads the sensor's velocities.
    pub fn uses_velocity(&self) -> bool {
        matches!(&self.kind, Kind::Lqr { estimator, .. } if estimator.reads_velocity())
    }

    /// `u_k` from the sample `(q_k, q'_k)` of the next tick, into `u` (m
    /// values); advances the law's state by one tick.
    pub fn command(&mut self, q: &[f64], qd: &[f64], u: &mut [f64]) {
        let (n, m) = (self.dof, self.inputs);
        debug_assert!(q.len() == n && qd.len() == n && u.len() == m);
        match &mut self.kind {
            Kind::Pdp(line) => line.command(q, u),
            Kind::Lqr { k, estimator } => {
                let x = estimator.update(q, qd);
                for i in 0..m {
                    u[i] = -dot(&k[i * 2 * n..(i + 1) * 2 * n], x);
                }
            }
        }
        if let Some(limit) = self.saturation {
            for v in u.iter_mut() {
                *v = v.clamp(-limit, limit);
            }
        }
        if let Kind::Lqr { estimator, .. } = &mut self.kind {
            estimator.sent(u);
        }
    }

    /// `ticks` ticks passed without a sample (they never arrived): each is
    /// a tick without a measurement (see the module's documentation).
    pub fn lost(&mut self, ticks: u64) {
        match &mut self.kind {
            Kind::Pdp(line) => line.hold(ticks),
            Kind::Lqr { estimator, .. } => estimator.skip(ticks),
        }
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests;
