//! The spectrum engine: characteristic roots of linear retarded DDEs.
//!
//! Roots to the right of a vertical line `Re s = r` are found in three
//! stages, on a problem given by its first-order form (which is
//! discretized) and its characteristic matrix in the smallest size (on which
//! every root is refined): for `M q'' + C q' + K q + K_d q(t - tau) = 0` the
//! n x n matrix `M s^2 + C s + K + K_d e^{-s tau}` of Eq. (30), half the size
//! of the first-order one ([`DelayEquation`]).
//! 1. Approximations. Every root right of the line lies in a disc
//!    `|s| <= R(r)` ([`CharacteristicMatrix::root_radius`]). One Chebyshev
//!    collocation size N of the infinitesimal generator ([`collocation`]) is
//!    chosen a priori, so that its eigenfunctions `e^{s theta}` are resolved
//!    on the whole disc. Its eigenvalues come from a dense eigensolver for
//!    small matrices, and for large ones from shift-invert Krylov-Schur
//!    iterations on the collocation operator (`krylov.rs`), whose inverse
//!    costs one solve with a d x d matrix (the characteristic matrix with
//!    `e^{-sigma tau}` replaced by its collocation value) and O(N^2 d)
//!    work: enough eigenvalues are asked for to cover the disc, and the
//!    count grows until the farthest one lies outside it. A solver that does
//!    not converge is retried (other sizes, other start vectors, the dense
//!    solver) by the engine itself, never by its callers.
//! 2. Refinement. Newton's method on the bordered characteristic matrix
//!    from every approximation with `Im >= 0` in the region (conjugates are
//!    mirrored), kept only if its backward error is tiny: spurious
//!    eigenvalues of the discretization (reference oracle O8) never reach
//!    the output. The backward error uses the coefficients' norms computed
//!    once, and an SVD only when the Newton vector leaves it borderline.
//! 3. Clusters. Where Newton converges linearly, or several approximations
//!    lead to one root, contour integrals on a small circle (`contour.rs`)
//!    give the number m of roots inside (the argument principle) and their
//!    power sums `sum_i (s_i - c)^k`, k <= m; Newton's identities turn the
//!    sums into the m roots. Distinct ones are refined by Newton and listed
//!    as simple roots, however close (two real roots where a complex pair
//!    meets the real axis, paper Fig. 6); ones that agree to the resolution
//!    of the sums are one root of multiplicity m at their mean, exact where
//!    Newton alone stalls at `eps^(1/m)` (reference oracle O5a).
//!
//! The size is confirmed by the refined roots: when an approximation inside
//! the disc leads to no root near it (inaccurate, or spurious), the size is
//! enlarged by half and the two root sets must agree.
//!
//! [`Engine::Baseline`] keeps the previous engine (several dense sizes per
//! call, Newton on the first-order matrix, a contour around every root,
//! SVD residuals), for comparison in the benchmarks and as an independent
//! method in the tests.

mod argument;
mod baseline;
mod characteristic;
pub mod collocation;
mod contour;
mod dde;
mod engine;
mod equation;
mod krylov;
mod refine;

pub use argument::count_right_of;
pub use characteristic::{CharacteristicMatrix, NewtonRoot};
pub use dde::{C64, Dde};
pub use equation::DelayEquation;

/// A characteristic root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// The root s.
    pub s: C64,
    /// Its algebraic multiplicity.
    pub multiplicity: usize,
    /// Its backward error: the smallest relative change of the coefficients
    /// of the characteristic matrix that makes `s` an exact root (see
    /// [`CharacteristicMatrix::backward_error`]).
    pub residual: f64,
}

/// The characteristic roots with real part `>= right_of`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// The roots, rightmost first (then by descending imaginary part).
    pub roots: Vec<Root>,
    /// The line: every root with real part `>= right_of` is listed.
    pub right_of: f64,
    /// Collocation intervals N of the final discretization (0 for an ODE).
    pub nodes: usize,
    /// Size of the final collocation matrix (of the operator, for Krylov).
    pub matrix_size: usize,
    /// False when a size limit stopped the discretization short of the
    /// disc that holds every root right of the line, or short of a
    /// confirmation: the list may then be incomplete.
    pub resolved: bool,
}

impl Spectrum {
    /// The largest real part of any listed root (`-inf` when none).
    pub fn abscissa(&self) -> f64 {
        self.roots.first().map_or(f64::NEG_INFINITY, |r| r.s.re)
    }

    /// Number of roots with real part `> threshold`, with multiplicity.
    pub fn count_right_of(&self, threshold: f64) -> usize {
        self.roots.iter().filter(|r| r.s.re > threshold).map(|r| r.multiplicity).sum()
    }

    /// Number of roots in the closed right half plane, with multiplicity: a
    /// root on the imaginary axis (to a relative `1e-10`) counts, since it
    /// rules out asymptotic stability.
    pub fn unstable_count(&self) -> usize {
        self.roots.iter().filter(|r| r.s.re >= -ON_LINE * (1.0 + r.s.norm())).map(|r| r.multiplicity).sum()
    }
}

/// Which engine computes the spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// Dense eigenvalues for collocation matrices up to [`KRYLOV_FROM`],
    /// shift-invert Krylov above.
    #[default]
    Auto,
    /// Dense eigenvalues of the collocation matrix, whatever its size.
    Dense,
    /// Shift-invert Krylov on the collocation operator, whatever its size.
    Krylov,
    /// The previous engine (for comparisons): dense collocation at sizes
    /// growing by half until two agree, Newton on the first-order matrix, a
    /// contour integral around every root, SVD residuals.
    Baseline,
}

/// Collocation matrices from this size on are left to the Krylov solver by
/// [`Engine::Auto`].
pub const KRYLOV_FROM: usize = 200;

/// Limits of the engine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumOptions {
    /// Largest collocation matrix to build and solve densely.
    pub max_matrix_size: usize,
    /// Largest collocation operator for the Krylov solver (its basis holds
    /// a few hundred vectors of this length).
    pub max_operator_size: usize,
    /// Fewest collocation intervals.
    pub min_nodes: usize,
    /// The engine.
    pub engine: Engine,
    /// For tests of the retry policy: the first this many eigenvalue solves
    /// of each call report non-convergence, as a QR or Krylov iteration that
    /// fails would (0 in production).
    pub injected_failures: usize,
}

impl Default for SpectrumOptions {
    fn default() -> Self {
        Self {
            max_matrix_size: 2000,
            max_operator_size: 200_000,
            min_nodes: 12,
            engine: Engine::Auto,
            injected_failures: 0,
        }
    }
}

/// Why no spectrum could be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    /// A matrix entry or delay is not finite, a delay is negative, or the
    /// matrices do not match in shape.
    #[error("the delay equation has a non-finite entry, a negative delay or matrices of different shapes")]
    BadInput,
    /// The leading coefficient (the mass matrix) is singular.
    #[error("the mass matrix is singular")]
    SingularLeading,
    /// The eigenvalue iteration of the collocation matrix did not converge,
    /// at every size and with every solver the retry policy tried.
    #[error("the eigenvalue iteration did not converge (collocation size {0}, after {RETRIES} retries)")]
    NoConvergence(usize),
}

/// Retries of an eigenvalue solve that does not converge (each with one more
/// collocation node; the Krylov solver also with another start vector and
/// the dense solver).
pub const RETRIES: usize = 4;

/// Every characteristic root of `equation` with real part `>= right_of`.
pub fn roots_right_of(
    equation: &impl DelayEquation,
    right_of: f64,
    options: &SpectrumOptions,
) -> Result<Spectrum, SpectrumError> {
    match options.engine {
        Engine::Baseline => baseline::roots_right_of(&equation.first_order()?, right_of, options),
        _ => engine::roots_right_of(&engine::Problem::new(equation)?, right_of, options),
    }
}

/// The rightmost characteristic roots: every root with real part at least
/// `abscissa - window`.
pub fn rightmost(
    equation: &impl DelayEquation,
    window: f64,
    options: &SpectrumOptions,
) -> Result<Spectrum, SpectrumError> {
    match options.engine {
        Engine::Baseline => baseline::rightmost(&equation.first_order()?, window, options),
        _ => engine::rightmost(&engine::Problem::new(equation)?, window, options),
    }
}

/// The same roots with the same total multiplicity, in any order (conjugate
/// pairs share a real part up to rounding, so sorted order is not stable).
/// Near a multiple or nearly multiple root one size may resolve two roots
/// where the other reports their cluster, and roots a rounding-noise apart
/// move by that noise: such roots (multiple, or with a neighbour within
/// `GROUP`) agree to `2 GROUP`.
fn same_roots(a: &[Root], b: &[Root]) -> bool {
    let total = |r: &[Root]| r.iter().map(|x| x.multiplicity).sum::<usize>();
    let crowded = |list: &[Root], x: &Root| {
        x.multiplicity > 1 || list.iter().any(|y| y.s != x.s && (y.s - x.s).norm() <= GROUP * (1.0 + x.s.norm()))
    };
    let close = |x: &Root, y: &Root| {
        let tol = if crowded(a, x) || crowded(b, y) { 2.0 * GROUP } else { 1e-7 };
        (x.s - y.s).norm() <= tol * (1.0 + x.s.norm())
    };
    total(a) == total(b)
        && a.iter().all(|x| b.iter().any(|y| close(x, y)))
        && b.iter().all(|y| a.iter().any(|x| close(x, y)))
}

/// Relative distance within which a root counts as lying on a line.
const ON_LINE: f64 = 1e-10;

/// Relative radius within which refined iterates count as one root: wider
/// than the `eps^(1/m)` scatter Newton leaves around a root of multiplicity
/// up to about 6.
const GROUP: f64 = 1e-3;
