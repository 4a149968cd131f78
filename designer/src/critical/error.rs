//! The error of critical-delay and stable-interval computations.

use crate::spectrum::SpectrumError;

/// Why critical delays or stable intervals could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CriticalError {
    /// `tau_max` is not a finite positive number.
    #[error("tau_max must be finite and > 0, got {0}")]
    BadTauMax(f64),
    /// A matrix has no rows.
    #[error("the system has dimension 0")]
    Empty,
    /// A matrix has the wrong shape.
    #[error("{name} is {rows} x {cols}, expected {expected} x {expected}")]
    Shape {
        /// Which matrix.
        name: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// The system dimension.
        expected: usize,
    },
    /// A matrix has a NaN or infinite entry.
    #[error("{0} has a non-finite entry")]
    NonFinite(&'static str),
    /// The mass matrix is singular.
    #[error("the mass matrix is singular")]
    SingularMass,
    /// `det(K + K_d) = 0` (first order: `det(A0 + A1) = 0`): `s = 0` is a
    /// characteristic root for every delay, a real root on the axis that no
    /// delay moves (not a crossing family).
    #[error("s = 0 is a characteristic root for every delay (det(K + K_d) = 0, sigma_min ratio {ratio:.3e})")]
    RootAtZero {
        /// `sigma_min / sigma_max` of `K + K_d` (or `A0 + A1`).
        ratio: f64,
    },
    /// `s = i omega` is a characteristic root for every delay (for example a
    /// mode the delayed term does not reach, or `K_d = 0`).
    #[error("s = {omega}i is a characteristic root for every delay")]
    FixedImaginaryRoot {
        /// The frequency, rad/s.
        omega: f64,
    },
    /// [`Method::RankOne`](super::Method::RankOne) was asked for a system it does not cover.
    #[error("the rank-one path needs C = 0 and rank K_d = 1 (damped: {damped}, rank: {rank})")]
    RankOneInapplicable {
        /// Whether C is non-zero.
        damped: bool,
        /// The numerical rank of K_d.
        rank: usize,
    },
    /// The eigenvalue iteration for `A0 + e^{-i phi} A1` did not converge.
    #[error("the eigenvalue iteration did not converge at phase {phi}")]
    EigenNoConvergence {
        /// The phase phi, rad.
        phi: f64,
    },
    /// The sweep saw the number of right half-plane eigenvalues change in a
    /// phase interval without resolving the crossing inside it.
    #[error("the phase sweep could not resolve a crossing in phi in [{from}, {to}]")]
    SweepIncomplete {
        /// Start of the interval, rad.
        from: f64,
        /// End of the interval, rad.
        to: f64,
    },
    /// The root at the crossing is not simple, so `ds/dtau` is undefined.
    #[error("the root s = {omega}i at tau = {tau} is not simple")]
    MultipleRoot {
        /// The delay, s.
        tau: f64,
        /// The frequency, rad/s.
        omega: f64,
    },
    /// More crossings than [`MAX_CROSSINGS`](super::MAX_CROSSINGS) lie below `tau_max`.
    #[error("more than {limit} critical delays lie below tau_max = {tau_max}")]
    TooManyCrossings {
        /// The limit.
        limit: usize,
        /// The requested tau_max, s.
        tau_max: f64,
    },
    /// A crossing passed to [`stable_intervals`](super::stable_intervals) has a non-finite delay.
    #[error("a crossing has a non-finite delay {0}")]
    BadCrossing(f64),
    /// The spectrum engine failed at a test delay.
    #[error("spectrum at tau = {tau}: {source}")]
    Spectrum {
        /// The test delay, s.
        tau: f64,
        /// The engine's error.
        source: SpectrumError,
    },
    /// The spectrum engine hit its size limit at a test delay, so the count
    /// of unstable roots may be incomplete.
    #[error("the spectrum at tau = {tau} is not resolved within the size limit")]
    Unresolved {
        /// The test delay, s.
        tau: f64,
    },
}
