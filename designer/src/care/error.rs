//! The errors of [`super::care`].

use thiserror::Error;

use super::C64;

/// Why [`care`] found no stabilizing solution (or would not trust it).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CareError {
    /// A matrix has the wrong shape (or `A` is empty, or `B` has no column).
    #[error("{matrix} is {rows}x{cols}, expected {expected}")]
    Shape {
        /// Which matrix: `"A"`, `"B"`, `"Q"` or `"R"`.
        matrix: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// The shape it should have, e.g. `"4x4 (like A)"`.
        expected: String,
    },
    /// An input entry is NaN or infinite.
    #[error("{matrix} has the non-finite entry {value} at ({row}, {col})")]
    NonFinite {
        /// Which matrix.
        matrix: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The entry.
        value: f64,
    },
    /// `R` is not symmetric positive definite.
    #[error(
        "R must be symmetric positive definite: smallest eigenvalue {min_eigenvalue:e}, \
         relative asymmetry {asymmetry:e}"
    )]
    RNotPositiveDefinite {
        /// The smallest eigenvalue of `(R + Rᵀ) / 2`.
        min_eigenvalue: f64,
        /// `‖R − Rᵀ‖_F / ‖R‖_F`.
        asymmetry: f64,
    },
    /// `Q` is not symmetric positive semidefinite.
    #[error(
        "Q must be symmetric positive semidefinite: smallest eigenvalue {min_eigenvalue:e}, \
         relative asymmetry {asymmetry:e}"
    )]
    QNotSymmetricPsd {
        /// The smallest eigenvalue of `(Q + Qᵀ) / 2`.
        min_eigenvalue: f64,
        /// `‖Q − Qᵀ‖_F / ‖Q‖_F`.
        asymmetry: f64,
    },
    /// `(A, B)` is not stabilizable: `[A − λI, B]` loses rank at an
    /// eigenvalue `λ` of `A` with `Re λ >= 0`, a mode no input can move.
    #[error(
        "(A, B) is not stabilizable: the mode at eigenvalue {eigenvalue} is uncontrollable \
         (smallest singular value of [A - λI, B] is {sigma_min:e} of its norm)"
    )]
    NotStabilizable {
        /// The uncontrollable eigenvalue of `A`.
        eigenvalue: C64,
        /// `σ_min([A − λI, B]) / ‖[A, B]‖_F`.
        sigma_min: f64,
    },
    /// `(Q^{1/2}, A)` has an unobservable mode on the imaginary axis:
    /// `[A − λI; Q^{1/2}]` loses rank at an eigenvalue with `Re λ ≈ 0`, so
    /// the Hamiltonian has eigenvalues on the imaginary axis and no
    /// stabilizing solution exists. (Unobservable modes with `Re λ > 0`
    /// are allowed: the stabilizing solution still exists, singular on them.)
    #[error(
        "(Q^(1/2), A) is not detectable on the imaginary axis: the mode at eigenvalue \
         {eigenvalue} is unobservable (smallest singular value of [A - λI; Q^(1/2)] is \
         {sigma_min:e} of its norm)"
    )]
    NotDetectable {
        /// The unobservable eigenvalue of `A`.
        eigenvalue: C64,
        /// `σ_min([A − λI; Q^{1/2}]) / ‖[A; Q^{1/2}]‖_F`.
        sigma_min: f64,
    },
    /// The Hamiltonian matrix has an eigenvalue on (or numerically at) the
    /// imaginary axis, found when its sign iteration broke down; the
    /// problem is at the edge of stabilizability/detectability.
    #[error("the Hamiltonian matrix has the eigenvalue {eigenvalue} on the imaginary axis")]
    HamiltonianImaginaryEigenvalue {
        /// The offending eigenvalue of `H`.
        eigenvalue: C64,
    },
    /// The sign-function iteration (or an eigenvalue computation) did not
    /// converge.
    #[error("{stage} did not converge after {iterations} iterations (last relative change {last_change:e})")]
    NoConvergence {
        /// Which computation: `"matrix sign iteration"`, `"Schur form of A"`, ...
        stage: &'static str,
        /// Iterations spent.
        iterations: usize,
        /// The last relative change `‖Z_{k+1} − Z_k‖_F / ‖Z_{k+1}‖_F` (NaN
        /// where not applicable).
        last_change: f64,
    },
    /// The stable invariant subspace is not of the graph form `[I; X]`.
    #[error("the stable invariant subspace of the Hamiltonian is not a graph [I; X] (rcond {rcond:e})")]
    SingularSubspace {
        /// Estimated reciprocal condition of `[W12; W22 + I]` (ratio of the
        /// extreme diagonal entries of its R factor).
        rcond: f64,
    },
    /// The computed `X` misses the acceptance threshold on the residual.
    #[error("the Riccati residual {residual:e} exceeds the tolerance {tolerance:e}")]
    Inaccurate {
        /// The relative residual reached.
        residual: f64,
        /// [`RESIDUAL_TOLERANCE`].
        tolerance: f64,
    },
    /// The computed `X` is not positive semidefinite.
    #[error("the computed X is not positive semidefinite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveSemidefinite {
        /// The smallest eigenvalue of `X`.
        min_eigenvalue: f64,
    },
    /// `A − B K` is not strictly stable.
    #[error("the closed loop A - BK is not strictly stable: eigenvalue {eigenvalue}")]
    NotStabilizing {
        /// The closed-loop eigenvalue with the largest real part.
        eigenvalue: C64,
    },
}
