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

use nalgebra::{Complex, DMatrix};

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

mod checks;
mod error;
mod sign;

use checks::*;
pub use error::CareError;
use sign::*;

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
pub fn care(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Care, CareError> {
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
pub fn lqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Care, CareError> {
    care(a, b, q, r)
}

/// The relative residual of a candidate `X` for
/// `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0`:
/// `‖Aᵀ X + X A − X G X + Q‖_F / (2 ‖Aᵀ X‖_F + ‖X G X‖_F + ‖Q‖_F)` with
/// `G = B R⁻¹ Bᵀ`.
///
/// Returns `NaN` when the shapes do not fit or `R` is not invertible (so
/// that any `residual < tol` test fails).
pub fn residual(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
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
