//! Exact critical delays of a single-delay closed loop (§3.2, Eqs. 37-42).
//!
//! A critical delay is a `tau > 0` at which the characteristic equation of
//! Eq. (37),
//!
//! `D(s, tau) = det(M s^2 + C s + K + K_d e^{-s tau}) = 0`,
//!
//! has a root on the imaginary axis, `s = i omega` with `omega >= 0`. Writing
//! `z = e^{-i omega tau} = e^{-i phi}`, every crossing `(omega, phi)` gives
//! the family of Eq. (42), `tau_l = (phi + 2 l pi) / omega`, `l = 0, 1, ...`
//! (here `phi = -theta` of the paper, taken in `[0, 2 pi)`).
//!
//! The paper finds the crossing frequencies as the roots of the eliminant
//! `F(omega)` of Eqs. (39)-(40). Its coefficients are ill-conditioned
//! (reference §2, method 1), so the elimination is replaced here by two exact
//! computations that never form `F`:
//!
//! * [`rank_one`]: when `K_d` has rank one (a single input) and `C = 0`,
//!   `det(K - omega^2 M + z K_d)` is linear in `z` with real coefficients, so
//!   `z = +-1` exactly and the frequencies are generalized eigenvalues of
//!   `(K + K_d, M)` and `(K - K_d, M)`: the two factors of `F` (reference §2,
//!   "Structural facts"), and Eq. (42) with `theta` in `{0, pi}`.
//! * [`phase_sweep`]: in general, sweep `phi` over `[0, 2 pi)`, find where an
//!   eigenvalue of `A0 + e^{-i phi} A1` crosses the imaginary axis, and
//!   refine `(phi, omega)` by Newton's method on `det(i omega I - A0 -
//!   e^{-i phi} A1) = 0` (reference §2, method 5).
//!
//! Each crossing carries `ds/dtau` from Lemma 2 (Eqs. 33-34), whose real part
//! says whether the pair of roots moves right (destabilizing) or left; see
//! [`direction`]. [`stable_intervals`] then counts the unstable roots with
//! the spectrum engine once between each pair of consecutive crossings.
//!
//! ```
//! use designer::closed_loop::DelayedSecondOrder;
//! use designer::critical::{critical_delays, Direction};
//! use nalgebra::DMatrix;
//! // Reference oracle O3: q'' + 6 q - 3 q(t - tau) = 0 first loses stability
//! // at tau = pi / 3, where a pair of roots crosses at s = +-3i.
//! let one = |v: f64| DMatrix::from_element(1, 1, v);
//! let mode = DelayedSecondOrder {
//!     mass: one(1.0), damping: one(0.0), stiffness: one(6.0),
//!     delayed_stiffness: one(-3.0), tau: 0.0,
//! };
//! let crossings = critical_delays(&mode, 5.0).unwrap();
//! assert!((crossings[0].tau - std::f64::consts::PI / 3.0).abs() < 1e-13);
//! assert!((crossings[0].omega - 3.0).abs() < 1e-13);
//! assert_eq!(crossings[0].direction, Direction::Destabilizing);
//! ```

pub mod direction;
mod error;
mod intervals;
pub mod phase_sweep;
pub mod rank_one;

pub use error::CriticalError;
pub use intervals::{stable_intervals, stable_intervals_first_order};

use std::f64::consts::PI;

use nalgebra::DMatrix;

use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::C64;

/// Which way a pair of roots crosses the imaginary axis as `tau` increases:
/// the sign of `Re ds/dtau` at the crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// `Re ds/dtau > 0`: the pair enters the right half-plane.
    Destabilizing,
    /// `Re ds/dtau <= 0`: the pair leaves it.
    Stabilizing,
}

/// One critical delay: a root `s = i omega` of Eq. (37) at `tau`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// The critical delay tau > 0, s.
    pub tau: f64,
    /// The crossing frequency omega >= 0, rad/s (the root is `i omega`, and
    /// its conjugate `-i omega` crosses with it).
    pub omega: f64,
    /// The sign of `Re ds/dtau`.
    pub direction: Direction,
    /// `ds/dtau` at `s = i omega` (Lemma 2, Eq. 34).
    pub ds_dtau: C64,
}

/// How the crossing frequencies are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// [`Method::RankOne`] when it applies (`C = 0`, rank `K_d` = 1), else
    /// [`Method::PhaseSweep`].
    #[default]
    Auto,
    /// The exact factorization `z = +-1` ([`rank_one`]); an error when
    /// `C != 0` or rank `K_d != 1`.
    RankOne,
    /// The phase sweep with Newton refinement ([`phase_sweep`]).
    PhaseSweep,
}

/// The most critical delays one call returns.
pub const MAX_CROSSINGS: usize = 100_000;

/// A crossing family `z = e^{-i phi}`, `s = i omega`: the root `i omega`
/// appears at `tau_l = (phi + 2 l pi) / omega` (Eq. 42).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Family {
    /// The phase phi in `[0, 2 pi)`, rad (`e^{-i omega tau} = e^{-i phi}`).
    pub phi: f64,
    /// The frequency omega > 0, rad/s.
    pub omega: f64,
}

/// Every delay `0 < tau <= tau_max` at which a characteristic root of
/// `M q'' + C q' + K q + K_d q(t - tau) = 0` lies on the imaginary axis
/// (`s = i omega`, `omega >= 0`), ascending in tau, with [`Method::Auto`].
/// The system's own `tau` is ignored.
///
/// # Errors
///
/// Bad input ([`CriticalError::BadTauMax`], `Shape`, `NonFinite`, `Empty`,
/// `SingularMass`); a root on the axis that no delay moves: `s = 0` when
/// `det(K + K_d) = 0` ([`CriticalError::RootAtZero`]) or `s = i omega` for
/// every delay ([`CriticalError::FixedImaginaryRoot`]); a crossing that is
/// not a simple root ([`CriticalError::MultipleRoot`]); and failures of the
/// numerical steps (`EigenNoConvergence`, `SweepIncomplete`).
pub fn critical_delays(system: &DelayedSecondOrder, tau_max: f64) -> Result<Vec<Crossing>, CriticalError> {
    critical_delays_with(system, tau_max, Method::Auto)
}

/// [`critical_delays`] with a chosen [`Method`].
pub fn critical_delays_with(
    system: &DelayedSecondOrder,
    tau_max: f64,
    method: Method,
) -> Result<Vec<Crossing>, CriticalError> {
    check_tau_max(tau_max)?;
    check_second_order(system)?;
    let families = crossing_families(system, method)?;
    expand(&families, tau_max, |omega, tau| direction::second_order(system, omega, tau))
}

/// The crossing families of a second-order system (each `(phi, omega)` once,
/// `omega > 0`), before they are expanded into delays.
pub fn crossing_families(system: &DelayedSecondOrder, method: Method) -> Result<Vec<Family>, CriticalError> {
    check_second_order(system)?;
    let damped = system.damping.iter().any(|v| *v != 0.0);
    let rank = rank_one::numerical_rank(&system.delayed_stiffness);
    let exact = !damped && rank == 1;
    match method {
        Method::RankOne if !exact => Err(CriticalError::RankOneInapplicable { damped, rank }),
        Method::RankOne => rank_one::families(system),
        Method::Auto if exact => rank_one::families(system),
        Method::Auto | Method::PhaseSweep => phase_sweep::families_second_order(system),
    }
}

/// Every delay `0 < tau <= tau_max` at which `x' = A0 x + A1 x(t - tau)` has
/// a characteristic root `s = i omega`, `omega >= 0`, ascending in tau (by
/// the phase sweep; reference oracle O6).
pub fn critical_delays_first_order(
    a0: &DMatrix<f64>,
    a1: &DMatrix<f64>,
    tau_max: f64,
) -> Result<Vec<Crossing>, CriticalError> {
    check_tau_max(tau_max)?;
    check_first_order(a0, a1)?;
    let families = phase_sweep::families(a0, a1)?;
    expand(&families, tau_max, |omega, tau| direction::first_order(a0, a1, omega, tau))
}

/// Expands crossing families into delays `tau_l = (phi + 2 l pi) / omega`
/// in `(0, tau_max]` (Eq. 42; `l >= 1` when `phi = 0`), each with its
/// `ds/dtau`, sorted by tau.
fn expand(
    families: &[Family],
    tau_max: f64,
    ds_dtau: impl Fn(f64, f64) -> Result<C64, CriticalError>,
) -> Result<Vec<Crossing>, CriticalError> {
    let estimate: f64 = families.iter().map(|f| tau_max * f.omega / (2.0 * PI) + 1.0).sum();
    if !(estimate <= MAX_CROSSINGS as f64) {
        return Err(CriticalError::TooManyCrossings { limit: MAX_CROSSINGS, tau_max });
    }
    let mut crossings = Vec::new();
    for family in families {
        let first = if family.phi == 0.0 { 1 } else { 0 };
        for l in first.. {
            let tau = (family.phi + 2.0 * PI * l as f64) / family.omega;
            if tau > tau_max {
                break;
            }
            let ds = ds_dtau(family.omega, tau)?;
            let direction = if ds.re > 0.0 { Direction::Destabilizing } else { Direction::Stabilizing };
            crossings.push(Crossing { tau, omega: family.omega, direction, ds_dtau: ds });
        }
    }
    crossings.sort_by(|a, b| a.tau.total_cmp(&b.tau).then(a.omega.total_cmp(&b.omega)));
    Ok(crossings)
}

fn check_tau_max(tau_max: f64) -> Result<(), CriticalError> {
    (tau_max.is_finite() && tau_max > 0.0).then_some(()).ok_or(CriticalError::BadTauMax(tau_max))
}

fn check_matrix(m: &DMatrix<f64>, name: &'static str, n: usize) -> Result<(), CriticalError> {
    if m.shape() != (n, n) {
        return Err(CriticalError::Shape { name, rows: m.nrows(), cols: m.ncols(), expected: n });
    }
    m.iter().all(|v| v.is_finite()).then_some(()).ok_or(CriticalError::NonFinite(name))
}

fn check_second_order(system: &DelayedSecondOrder) -> Result<(), CriticalError> {
    let n = system.mass.nrows();
    if n == 0 {
        return Err(CriticalError::Empty);
    }
    check_matrix(&system.mass, "the mass matrix M", n)?;
    check_matrix(&system.damping, "the damping matrix C", n)?;
    check_matrix(&system.stiffness, "the stiffness matrix K", n)?;
    check_matrix(&system.delayed_stiffness, "the delayed stiffness K_d", n)?;
    if system.mass.clone().lu().try_inverse().is_none() {
        return Err(CriticalError::SingularMass);
    }
    Ok(())
}

fn check_first_order(a0: &DMatrix<f64>, a1: &DMatrix<f64>) -> Result<(), CriticalError> {
    let n = a0.nrows();
    if n == 0 {
        return Err(CriticalError::Empty);
    }
    check_matrix(a0, "A0", n)?;
    check_matrix(a1, "A1", n)
}
