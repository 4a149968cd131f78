//! The rightmost characteristic root as the delay varies (Liu & Hu 2008,
//! §4.2, Fig. 6), and the delay that pushes it furthest left.
//!
//! For `M q'' + C q' + K q + K_d q(t - tau) = 0` the spectral abscissa
//! `alpha(tau) = max { Re s : det Delta(s, tau) = 0 }`, with
//! `Delta(s, tau) = M s^2 + C s + K + K_d e^{-s tau}` (Eq. 30), is followed
//! along a grid of delays by continuation: every root within a window of
//! the abscissa (those with `Im >= 0`; their conjugates are roots too) is
//! carried from one delay to the next by Newton's method on the n x n
//! `Delta(s, tau)`. Each grid point is then certified: the argument
//! principle counts the roots of `det Delta(s, tau)` right of the window's
//! line ([`crate::spectrum::count_right_of`]), and only where the count and
//! the tracked set disagree (or continuation looks unreliable) is the
//! spectrum computed afresh by the collocation engine
//! ([`crate::spectrum::rightmost`]). Every reported abscissa is the real
//! part of a converged root of the exact equation, never of an
//! approximation.
//!
//! ```
//! use designer::closed_loop::DelayedSecondOrder;
//! use designer::sweep::{SweepOptions, tau_sweep};
//! use nalgebra::DMatrix;
//! // The PDP mode q'' + 6 q - 3 q(t - tau) = 0: stable for small tau > 0.
//! let one = |v: f64| DMatrix::from_element(1, 1, v);
//! let mode = DelayedSecondOrder { mass: one(1.0), damping: one(0.0), stiffness: one(6.0),
//!     delayed_stiffness: one(-3.0), tau: 0.0 };
//! let taus: Vec<f64> = (0..=20).map(|i| 0.05 * i as f64).collect();
//! let sweep = tau_sweep(&mode, &taus, &SweepOptions::default()).unwrap();
//! assert!(sweep.points[0].abscissa.abs() < 1e-12); // tau = 0: s = ±i sqrt(3)
//! assert!(sweep.points[10].abscissa < 0.0);
//! ```

mod refine;
mod track;

pub use refine::{BEST_TAU_GRID, best_tau};

use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::{C64, SpectrumError, SpectrumOptions};
use track::Tracker;

/// One delay of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// The delay tau, s.
    pub tau: f64,
    /// The spectral abscissa `alpha(tau)`, 1/s.
    pub abscissa: f64,
    /// A root with real part `alpha(tau)` and `Im >= 0`.
    pub rightmost: C64,
}

/// The spectral abscissa along a grid of delays (Fig. 6).
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// One point per grid delay, in grid order.
    pub points: Vec<SweepPoint>,
    /// How many spectra were computed by the collocation engine.
    pub global_checks: usize,
    /// The delays after the first point where `alpha` crosses zero,
    /// refined between the grid points (a pair of roots crosses the
    /// imaginary axis there: a critical delay, Eqs. 37-42).
    pub zero_crossings: Vec<f64>,
    /// How many times a check found the continued roots incomplete: the
    /// count of the argument principle disagreed with them
    /// ([`Certification::Count`]), or a periodic check found a root right
    /// of every continued one ([`Certification::Periodic`]).
    pub corrections: usize,
}

/// How each grid point of a sweep is made sure of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Certification {
    /// The argument principle counts the roots right of the window's line
    /// at every point; the collocation engine runs only where the count
    /// and the continued roots disagree, or continuation fails.
    Count,
    /// The sweep before issue 15: the collocation engine at the first and
    /// last point, at least every this many points, and where continuation
    /// looks unreliable (a Newton failure or a step far off its prediction,
    /// roots merging, the abscissa off its linear extrapolation); a root it
    /// finds right of the continued ones is continued back to the previous
    /// check, raising the points it is right of.
    Periodic(usize),
}

/// Settings of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepOptions {
    /// Roots with real part `>= alpha - window` are tracked (default 1.0, 1/s).
    pub window: f64,
    /// How each point is certified (default [`Certification::Count`]).
    pub certification: Certification,
    /// Limits of the exact spectrum engine used by the checks.
    pub spectrum: SpectrumOptions,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self { window: 1.0, certification: Certification::Count, spectrum: SpectrumOptions::default() }
    }
}

/// Why a sweep could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The grid is empty, not strictly ascending, or has a negative or non-finite delay.
    #[error("the delay grid must be non-empty, strictly ascending, finite and >= 0")]
    BadGrid,
    /// A periodic check every 0 points, or a window that is not a positive finite number.
    #[error("the periodic checks must be at least 1 point apart and the window positive and finite")]
    BadOptions,
    /// The interval of [`best_tau`] is not `0 <= lo < hi < inf`.
    #[error("the delay interval ({lo}, {hi}) must satisfy 0 <= lo < hi < inf")]
    BadInterval {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// The mass matrix is singular or the matrices do not have matching shapes.
    #[error("the mass matrix is singular or the matrices do not match in shape")]
    BadSystem,
    /// The spectrum engine failed at this delay.
    #[error("the spectrum at tau = {tau} could not be computed: {source}")]
    Spectrum {
        /// The delay.
        tau: f64,
        /// The engine's error.
        source: SpectrumError,
    },
    /// The spectrum engine hit its size limit, or found no root, at this delay.
    #[error("the rightmost roots at tau = {tau} are not resolved (raise max_matrix_size)")]
    Unresolved {
        /// The delay.
        tau: f64,
    },
}

/// `alpha(tau)` on the grid `taus` (strictly ascending, `>= 0`; the
/// system's own `tau` is ignored), by continuation of the rightmost roots
/// of `det(M s^2 + C s + K + K_d e^{-s tau}) = 0` (§4.2, Fig. 6).
///
/// At each delay every tracked root (all roots within `options.window` of
/// the abscissa with `Im >= 0`) is predicted by its secant velocity and
/// corrected by Newton's method on the n x n characteristic matrix, and the
/// point is certified as `options.certification` says. A check by the
/// collocation engine replaces the tracked set by its own roots (a reported
/// multiple root first split by Newton into the simple roots it may stand
/// for). Every abscissa is the real part of a root of the exact equation.
/// `tau = 0` is allowed (an ODE: `K_d` adds to `K`).
pub fn tau_sweep(system: &DelayedSecondOrder, taus: &[f64], options: &SweepOptions) -> Result<Sweep, SweepError> {
    let (mut sweep, history) = Tracker::sweep(system, taus, options)?;
    let mut tracker = Tracker::new(system, options)?;
    sweep.zero_crossings = refine::zero_crossings(&mut tracker, taus, &sweep.points, &history)?;
    sweep.global_checks += tracker.checks();
    Ok(sweep)
}

fn check_grid(taus: &[f64], options: &SweepOptions) -> Result<(), SweepError> {
    let ascending = taus.windows(2).all(|w| w[0] < w[1]);
    if taus.is_empty() || !ascending || !taus.iter().all(|t| t.is_finite() && *t >= 0.0) {
        return Err(SweepError::BadGrid);
    }
    let periodic_ok = !matches!(options.certification, Certification::Periodic(0));
    if !(periodic_ok && options.window.is_finite() && options.window > 0.0) {
        return Err(SweepError::BadOptions);
    }
    Ok(())
}
