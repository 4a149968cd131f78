//! The continuous algebraic Riccati equation
//! `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0` and the LQR gain `K = R⁻¹ Bᵀ X`
//! (control law `u = −K x`), as used for the optimal state feedback
//! `K_sf = LQR(A_s, B_s, Q, r)` of the paper's Eq. (57) (Section 4.2, Step 1
//! of the under-actuated design).
//!
//! Method, chosen to stay accurate up to about a hundred states:
//!
//! 1. checks: shapes, finiteness, `R` symmetric positive definite, `Q`
//!    symmetric positive semidefinite, `(A, B)` stabilizable and no
//!    unobservable mode of `(Q^{1/2}, A)` on the imaginary axis (PBH rank
//!    tests by SVD at each eigenvalue concerned);
//! 2. the matrix sign function `W = sign(H)` of the Hamiltonian
//!    `H = [[A, −G], [−Q, −Aᵀ]]`, `G = B R⁻¹ Bᵀ`, by the determinant-scaled
//!    Newton iteration `Z ← (Z / c + c Z⁻¹) / 2`, `c = |det Z|^{1/2n}`;
//! 3. `X` from the stable invariant subspace `ker(W + I) = range [I; X]`,
//!    i.e. the least-squares solution of `[W12; W22 + I] X = −[W11 + I; W21]`,
//!    symmetrized;
//! 4. up to two Newton–Kleinman steps, each the Lyapunov equation
//!    `(A − BK)ᵀ X + X (A − BK) + Q + Kᵀ R K = 0` (see
//!    [`crate::lyapunov::lyap`]), kept only while they lower the residual;
//! 5. acceptance: relative residual below `1e-9`, `X` symmetric positive
//!    semidefinite, `A − BK` strictly stable.
//!
//! ```
//! use designer::care::care;
//! use nalgebra::DMatrix;
//! // Double integrator, Q = I, R = 1: K = [1, sqrt(3)].
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
//! let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
//! let sol = care(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
//! assert!((sol.gain[(0, 0)] - 1.0).abs() < 1e-12);
//! assert!((sol.gain[(0, 1)] - 3f64.sqrt()).abs() < 1e-12);
//! assert!(sol.residual < 1e-12 && sol.closed_loop.iter().all(|s| s.re < 0.0));
//! ```

use nalgebra::{Cholesky, Complex, DMatrix, Dyn, SymmetricEigen};
use thiserror::Error;

use crate::lyapunov::{self, lyap};

/// Complex double, for eigenvalues.
type C64 = Complex<f64>;

/// The acceptance threshold on [`Care::residual`].
pub const RESIDUAL_TOLERANCE: f64 = 1e-9;

/// Relative asymmetry `‖M − Mᵀ‖_F / ‖M‖_F` tolerated in `Q` and `R`.
const SYMMETRY_RTOL: f64 = 1e-12;
/// Eigenvalues down to `−PSD_RTOL · max |λ|` count as nonnegative (`Q`, `X`).
const PSD_RTOL: f64 = 1e-10;
/// `|Re λ| <= AXIS_RTOL · ‖A‖_F` counts as on the imaginary axis.
const AXIS_RTOL: f64 = 1e-8;
/// A PBH matrix whose smallest singular value is below `RANK_RTOL` times its
/// Frobenius norm counts as rank deficient.
const RANK_RTOL: f64 = 1e-10;
/// Iteration cap of the sign-function Newton iteration.
const MAX_SIGN_ITERATIONS: usize = 100;
/// Number of Newton–Kleinman polishing steps tried.
const POLISH_STEPS: usize = 2;

/// The stabilizing solution of the CARE and what follows from it.
#[derive(Debug, Clone, PartialEq)]
pub struct Care {
    /// The stabilizing solution `X = Xᵀ ⪰ 0` of
    /// `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0`.
    pub x: DMatrix<f64>,
    /// The optimal gain `K = R⁻¹ Bᵀ X` (m x n) of the control law `u = −K x`;
    /// the paper's `K_sf` (Eq. 57).
    pub gain: DMatrix<f64>,
    /// The closed-loop eigenvalues `eig(A − B K)`, all with negative real
    /// part, sorted by decreasing real part (the slowest first), a complex
    /// pair with the positive imaginary part first.
    pub closed_loop: Vec<C64>,
    /// The relative residual of `X`, see [`residual`]; below
    /// [`RESIDUAL_TOLERANCE`].
    pub residual: f64,
}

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

/// Solves `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0` for its stabilizing solution
/// and returns it with the LQR gain `K = R⁻¹ Bᵀ X`, the closed-loop
/// spectrum `eig(A − BK)` and the relative residual (see the module docs
/// for the method).
///
/// Shapes: `A` n x n (n >= 1), `B` n x m (m >= 1), `Q` n x n, `R` m x m.
///
/// # Errors
///
/// Every [`CareError`] variant; the input checks come first (shape,
/// finiteness, `R`, `Q`, stabilizability, detectability), then the
/// numerical ones.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Care, CareError> {
    check_shapes(a, b, q, r)?;
    for (name, m) in [("A", a), ("B", b), ("Q", q), ("R", r)] {
        check_finite(name, m)?;
    }
    let n = a.nrows();
    let r_chol = check_r(r)?;
    let (q_sym, q_half) = check_q(q)?;

    // G = B R⁻¹ Bᵀ, symmetrized.
    let g = b * r_chol.solve(&b.transpose());
    let g = (&g + g.transpose()) * 0.5;

    check_modes(a, b, &q_half)?;

    let w = sign_of_hamiltonian(a, &g, &q_sym)?;
    let x = stable_subspace_solution(&w, n)?;
    let mut best = (care_residual(a, &g, &q_sym, &x), x);

    // Newton–Kleinman polish.
    let r_sym = (r + r.transpose()) * 0.5;
    for _ in 0..POLISH_STEPS {
        let k = r_chol.solve(&(b.transpose() * &best.1));
        let ac = a - b * &k;
        let rhs = &q_sym + k.transpose() * &r_sym * &k;
        let Ok(next) = lyap(&ac.transpose(), &rhs) else { break };
        let next = (&next + next.transpose()) * 0.5;
        let res = care_residual(a, &g, &q_sym, &next);
        if res < best.0 {
            best = (res, next);
        } else {
            break;
        }
    }
    let (residual, x) = best;

    if residual.is_nan() || residual >= RESIDUAL_TOLERANCE {
        return Err(CareError::Inaccurate { residual, tolerance: RESIDUAL_TOLERANCE });
    }
    let gain = r_chol.solve(&(b.transpose() * &x));
    let mut closed_loop = lyapunov::eigenvalues(&(a - b * &gain)).ok_or(CareError::NoConvergence {
        stage: "Schur form of A - BK",
        iterations: 100 * n.max(10),
        last_change: f64::NAN,
    })?;
    closed_loop.sort_by(|p, q| q.re.total_cmp(&p.re).then(q.im.total_cmp(&p.im)));
    if let Some(&worst) = closed_loop.first()
        && (worst.re.is_nan() || worst.re >= 0.0)
    {
        return Err(CareError::NotStabilizing { eigenvalue: worst });
    }
    let x_eigs = symmetric_eigenvalues(&x, "X")?;
    let min_eigenvalue = x_eigs.iter().copied().fold(f64::INFINITY, f64::min);
    let max_abs = x_eigs.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if min_eigenvalue < -PSD_RTOL * max_abs {
        return Err(CareError::NotPositiveSemidefinite { min_eigenvalue });
    }
    Ok(Care { x, gain, closed_loop, residual })
}

/// The LQR design of the paper's Eq. (57), `K_sf = LQR(A_s, B_s, Q, r)`:
/// minimizes `∫ xᵀQx + uᵀRu dt` subject to `x' = A x + B u`; the same as
/// [`care`], whose [`Care::gain`] is `K_sf` (control `u = −K_sf x`).
///
/// # Errors
///
/// As [`care`].
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Care, CareError> {
    care(a, b, q, r)
}

/// The relative residual of a candidate `X` for
/// `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0`:
/// `‖Aᵀ X + X A − X G X + Q‖_F / (2 ‖Aᵀ X‖_F + ‖X G X‖_F + ‖Q‖_F)` with
/// `G = B R⁻¹ Bᵀ`.
///
/// Returns `NaN` when the shapes do not fit or `R` is not invertible (so
/// that any `residual < tol` test fails).
pub fn residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    if check_shapes(a, b, q, r).is_err() || x.shape() != a.shape() {
        return f64::NAN;
    }
    let Some(r_inv_bt) = r.clone().lu().solve(&b.transpose()) else { return f64::NAN };
    care_residual(a, &(b * r_inv_bt), q, x)
}

/// [`residual`] with `G = B R⁻¹ Bᵀ` given.
fn care_residual(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    let atx = a.transpose() * x;
    let xgx = x * g * x;
    let res = &atx + x * a - &xgx + q;
    let num = res.norm();
    if num == 0.0 {
        return 0.0;
    }
    num / (2.0 * atx.norm() + xgx.norm() + q.norm())
}

fn check_shapes(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(), CareError> {
    let n = a.nrows();
    let shape_err = |matrix, m: &DMatrix<f64>, expected: String| CareError::Shape {
        matrix,
        rows: m.nrows(),
        cols: m.ncols(),
        expected,
    };
    if n == 0 || a.ncols() != n {
        return Err(shape_err("A", a, "square with at least one state".into()));
    }
    let m = b.ncols();
    if b.nrows() != n || m == 0 {
        return Err(shape_err("B", b, format!("{n}xm with m >= 1 (rows like A)")));
    }
    if q.shape() != (n, n) {
        return Err(shape_err("Q", q, format!("{n}x{n} (like A)")));
    }
    if r.shape() != (m, m) {
        return Err(shape_err("R", r, format!("{m}x{m} (one row and column per input of B)")));
    }
    Ok(())
}

fn check_finite(matrix: &'static str, m: &DMatrix<f64>) -> Result<(), CareError> {
    for col in 0..m.ncols() {
        for row in 0..m.nrows() {
            let value = m[(row, col)];
            if !value.is_finite() {
                return Err(CareError::NonFinite { matrix, row, col, value });
            }
        }
    }
    Ok(())
}

fn relative_asymmetry(m: &DMatrix<f64>) -> f64 {
    let norm = m.norm();
    if norm == 0.0 { 0.0 } else { (m - m.transpose()).norm() / norm }
}

/// The eigenvalues of the symmetric part of `m`.
fn symmetric_eigenvalues(m: &DMatrix<f64>, name: &'static str) -> Result<Vec<f64>, CareError> {
    Ok(symmetric_eigen(m, name)?.eigenvalues.iter().copied().collect())
}

fn symmetric_eigen(m: &DMatrix<f64>, name: &'static str) -> Result<SymmetricEigen<f64, Dyn>, CareError> {
    let iterations = 100 * m.nrows().max(10);
    let stage = match name {
        "Q" => "symmetric eigensolver on Q",
        "R" => "symmetric eigensolver on R",
        _ => "symmetric eigensolver on X",
    };
    SymmetricEigen::try_new((m + m.transpose()) * 0.5, f64::EPSILON, iterations).ok_or(
        CareError::NoConvergence { stage, iterations, last_change: f64::NAN },
    )
}

/// `R` symmetric positive definite; returns the Cholesky factor of its
/// symmetric part.
fn check_r(r: &DMatrix<f64>) -> Result<Cholesky<f64, Dyn>, CareError> {
    let asymmetry = relative_asymmetry(r);
    let eigs = symmetric_eigenvalues(r, "R")?;
    let min_eigenvalue = eigs.iter().copied().fold(f64::INFINITY, f64::min);
    let max_eigenvalue = eigs.iter().copied().fold(0.0_f64, f64::max);
    let err = CareError::RNotPositiveDefinite { min_eigenvalue, asymmetry };
    if asymmetry > SYMMETRY_RTOL || min_eigenvalue <= f64::EPSILON * max_eigenvalue {
        return Err(err);
    }
    Cholesky::new((r + r.transpose()) * 0.5).ok_or(err)
}

/// `Q` symmetric positive semidefinite; returns its symmetric part and its
/// square root `Q^{1/2}`.
fn check_q(q: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), CareError> {
    let asymmetry = relative_asymmetry(q);
    let eig = symmetric_eigen(q, "Q")?;
    let min_eigenvalue = eig.eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    let max_abs = eig.eigenvalues.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if asymmetry > SYMMETRY_RTOL || min_eigenvalue < -PSD_RTOL * max_abs {
        return Err(CareError::QNotSymmetricPsd { min_eigenvalue, asymmetry });
    }
    let roots = eig.eigenvalues.map(|v| v.max(0.0).sqrt());
    let v = &eig.eigenvectors;
    let q_half = v * DMatrix::from_diagonal(&roots) * v.transpose();
    Ok(((q + q.transpose()) * 0.5, q_half))
}

/// PBH tests at the eigenvalues of `A` that matter: stabilizability for
/// `Re λ >= 0`, observability from `Q^{1/2}` for `Re λ ≈ 0`.
fn check_modes(a: &DMatrix<f64>, b: &DMatrix<f64>, q_half: &DMatrix<f64>) -> Result<(), CareError> {
    let n = a.nrows();
    let m = b.ncols();
    let lambdas = lyapunov::eigenvalues(a).ok_or(CareError::NoConvergence {
        stage: "Schur form of A",
        iterations: 100 * n.max(10),
        last_change: f64::NAN,
    })?;
    let a_norm = a.norm();
    let axis_tol = AXIS_RTOL * a_norm;
    let ab_norm = (a_norm * a_norm + b.norm_squared()).sqrt();
    let aq_norm = (a_norm * a_norm + q_half.norm_squared()).sqrt();
    let a_c = a.map(C64::from);
    for &lambda in lambdas.iter().filter(|l| l.im >= 0.0) {
        if lambda.re >= -axis_tol {
            let mut pbh = DMatrix::<C64>::zeros(n, n + m);
            pbh.columns_mut(0, n).copy_from(&a_c);
            pbh.columns_mut(n, m).copy_from(&b.map(C64::from));
            for i in 0..n {
                pbh[(i, i)] -= lambda;
            }
            let sigma_min = smallest_singular_value(pbh)? / ab_norm;
            if sigma_min <= RANK_RTOL {
                return Err(CareError::NotStabilizable { eigenvalue: lambda, sigma_min });
            }
        }
        if lambda.re.abs() <= axis_tol {
            let mut pbh = DMatrix::<C64>::zeros(2 * n, n);
            pbh.rows_mut(0, n).copy_from(&a_c);
            pbh.rows_mut(n, n).copy_from(&q_half.map(C64::from));
            for i in 0..n {
                pbh[(i, i)] -= lambda;
            }
            let sigma_min = smallest_singular_value(pbh)? / aq_norm;
            if sigma_min <= RANK_RTOL {
                return Err(CareError::NotDetectable { eigenvalue: lambda, sigma_min });
            }
        }
    }
    Ok(())
}

fn smallest_singular_value(m: DMatrix<C64>) -> Result<f64, CareError> {
    let iterations = 100 * m.nrows().max(m.ncols()).max(10);
    let svd = m.try_svd(false, false, f64::EPSILON, iterations).ok_or(CareError::NoConvergence {
        stage: "SVD of a PBH matrix",
        iterations,
        last_change: f64::NAN,
    })?;
    Ok(svd.singular_values.iter().copied().fold(f64::INFINITY, f64::min))
}

/// `sign(H)` for `H = [[A, −G], [−Q, −Aᵀ]]` by the scaled Newton iteration.
fn sign_of_hamiltonian(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, CareError> {
    let n = a.nrows();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    match matrix_sign(&h) {
        Ok(w) => Ok(w),
        Err(failure) => Err(diagnose_hamiltonian(&h).unwrap_or(failure)),
    }
}

/// `sign(Z0)` by `Z ← (Z / c + c Z⁻¹) / 2` with determinant scaling
/// `c = |det Z|^{1/N}` until the relative step is below 1e-2, unscaled after.
/// Stops when the relative change `‖Z_{k+1} − Z_k‖_F / ‖Z_{k+1}‖_F` drops
/// below 1e-13, or stagnates at the rounding level below 1e-8.
fn matrix_sign(z0: &DMatrix<f64>) -> Result<DMatrix<f64>, CareError> {
    let dim = z0.nrows() as f64;
    let mut z = z0.clone();
    let mut scaling = true;
    let mut previous = f64::INFINITY;
    let breakdown = |iterations, last_change| CareError::NoConvergence {
        stage: "matrix sign iteration",
        iterations,
        last_change,
    };
    for k in 1..=MAX_SIGN_ITERATIONS {
        let lu = z.clone().lu();
        let Some(inv) = lu.try_inverse() else { return Err(breakdown(k, previous)) };
        if inv.iter().any(|v| !v.is_finite()) {
            return Err(breakdown(k, previous));
        }
        let mut c = 1.0;
        if scaling {
            let log_det: f64 = lu.u().diagonal().iter().map(|d| d.abs().ln()).sum();
            let candidate = (log_det / dim).exp();
            if candidate.is_finite() && candidate > 0.0 {
                c = candidate;
            }
        }
        let next = (&z / c + inv * c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if !change.is_finite() {
            return Err(breakdown(k, change));
        }
        if change < 1e-2 {
            scaling = false;
        }
        if change <= 1e-13 || (change <= 1e-8 && change >= 0.5 * previous) {
            return Ok(z);
        }
        previous = change;
    }
    Err(breakdown(MAX_SIGN_ITERATIONS, previous))
}

/// After a sign-iteration breakdown: the Hamiltonian eigenvalue closest to
/// the imaginary axis, if it is (numerically) on it.
fn diagnose_hamiltonian(h: &DMatrix<f64>) -> Option<CareError> {
    let eigs = lyapunov::eigenvalues(h)?;
    let closest = eigs.into_iter().min_by(|p, q| p.re.abs().total_cmp(&q.re.abs()))?;
    (closest.re.abs() <= AXIS_RTOL * h.norm())
        .then_some(CareError::HamiltonianImaginaryEigenvalue { eigenvalue: closest })
}

/// `X` from `[W12; W22 + I] X = −[W11 + I; W21]` by least squares (QR).
fn stable_subspace_solution(w: &DMatrix<f64>, n: usize) -> Result<DMatrix<f64>, CareError> {
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.rows_mut(0, n).copy_from(&w.view((0, n), (n, n)));
    lhs.rows_mut(n, n).copy_from(&w.view((n, n), (n, n)));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.rows_mut(0, n).copy_from(&w.view((0, 0), (n, n)));
    rhs.rows_mut(n, n).copy_from(&w.view((n, 0), (n, n)));
    for i in 0..n {
        lhs[(n + i, i)] += 1.0;
        rhs[(i, i)] += 1.0;
    }
    let qr = lhs.qr();
    let r = qr.r();
    let diag = r.diagonal().map(f64::abs);
    let rcond = if diag.max() > 0.0 { diag.min() / diag.max() } else { 0.0 };
    if rcond.is_nan() || rcond <= f64::EPSILON {
        return Err(CareError::SingularSubspace { rcond });
    }
    let qtb = qr.q().transpose() * (-rhs);
    let x = r.solve_upper_triangular(&qtb).ok_or(CareError::SingularSubspace { rcond })?;
    if x.iter().any(|v| !v.is_finite()) {
        return Err(CareError::SingularSubspace { rcond });
    }
    Ok((&x + x.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, data: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, data)
    }

    #[test]
    fn stable_a_with_zero_q_gives_zero() {
        let a = m(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        let sol = care(&a, &m(2, 1, &[0.0, 1.0]), &DMatrix::zeros(2, 2), &m(1, 1, &[1.0])).unwrap();
        assert!(sol.x.norm() < 1e-14, "{}", sol.x);
    }

    #[test]
    fn unobservable_unstable_mode_is_still_solved() {
        // Q = 0, a = 1: x = 2 r a / b² mirrors the pole (stabilizing, PSD).
        let sol = care(&m(1, 1, &[1.0]), &m(1, 1, &[1.0]), &m(1, 1, &[0.0]), &m(1, 1, &[1.0])).unwrap();
        assert!((sol.x[(0, 0)] - 2.0).abs() < 1e-13);
        assert!((sol.closed_loop[0].re + 1.0).abs() < 1e-13);
    }

    #[test]
    fn undetectable_oscillator() {
        // An undamped oscillator that Q does not see: Hamiltonian eigenvalues ±i.
        let a = m(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = m(2, 1, &[0.0, 1.0]);
        match care(&a, &b, &DMatrix::zeros(2, 2), &m(1, 1, &[1.0])) {
            Err(CareError::NotDetectable { eigenvalue, .. }) => {
                assert!((eigenvalue - C64::new(0.0, 1.0)).norm() < 1e-12, "{eigenvalue}");
            }
            other => panic!("expected NotDetectable, got {other:?}"),
        }
    }

    #[test]
    fn nonsymmetric_or_indefinite_weights() {
        let a = -DMatrix::<f64>::identity(2, 2);
        let b = DMatrix::<f64>::identity(2, 2);
        let q = m(2, 2, &[1.0, 0.5, 0.0, 1.0]);
        assert!(matches!(care(&a, &b, &q, &b), Err(CareError::QNotSymmetricPsd { .. })));
        let q = m(2, 2, &[1.0, 0.0, 0.0, -1e-3]);
        assert!(matches!(care(&a, &b, &q, &b), Err(CareError::QNotSymmetricPsd { .. })));
        let r = m(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(matches!(
            care(&a, &b, &b, &r),
            Err(CareError::RNotPositiveDefinite { min_eigenvalue, .. }) if (min_eigenvalue + 1.0).abs() < 1e-12
        ));
    }

    #[test]
    fn residual_rejects_bad_shapes() {
        let a = DMatrix::<f64>::identity(2, 2);
        assert!(residual(&a, &a, &a, &a, &DMatrix::zeros(3, 3)).is_nan());
        assert!(residual(&a, &a, &a, &DMatrix::zeros(2, 2), &a).is_nan());
    }
}
