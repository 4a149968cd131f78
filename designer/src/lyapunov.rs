//! The continuous Lyapunov equation `A X + X Aᵀ + Q = 0` (python-control's
//! `lyap` convention; SciPy's `solve_continuous_lyapunov(a, q)` solves
//! `A X + X Aᴴ = q`, i.e. the opposite sign of `Q`).
//!
//! In the paper it appears as Eq. (60), the closed-loop covariance
//! `(A_s − B_s K_sf) V + V (A_s − B_s K_sf)ᵀ + Q = 0` from which the
//! suboptimal position gain of Eq. (59) is formed (Section 4.2).
//!
//! The solver is Bartels–Stewart: the real Schur form `A = U T Uᵀ` turns the
//! equation into `T Y + Y Tᵀ = −Uᵀ Q U` with `X = U Y Uᵀ`; because `T` is
//! quasi-upper-triangular (1x1 blocks for real eigenvalues, 2x2 blocks for
//! complex pairs), `Y` follows block column by block column, from the last
//! one back, each block from a Sylvester equation with at most four unknowns.
//! The equation has a unique solution exactly when no two eigenvalues of `A`
//! satisfy `λi + λj = 0`.
//!
//! ```
//! use designer::lyapunov::{lyap, residual};
//! use nalgebra::DMatrix;
//! // A = diag(-1, -2), Q = I: X = diag(1/2, 1/4).
//! let a = DMatrix::from_diagonal(&nalgebra::dvector![-1.0, -2.0]);
//! let q = DMatrix::identity(2, 2);
//! let x = lyap(&a, &q).unwrap();
//! assert!((x[(0, 0)] - 0.5).abs() < 1e-15 && (x[(1, 1)] - 0.25).abs() < 1e-15);
//! assert!(residual(&a, &x, &q) < 1e-15);
//! ```

use nalgebra::{Complex, DMatrix};
use thiserror::Error;

/// Complex double, for eigenvalues.
type C64 = Complex<f64>;

/// `|λi + λj| <= SINGULAR_RTOL · ‖A‖_F` counts as a singular equation.
const SINGULAR_RTOL: f64 = 1e-12;

/// `‖Q − Qᵀ‖_F <= SYMMETRY_RTOL · ‖Q‖_F` counts as symmetric `Q`, and the
/// solution is then symmetrized.
const SYMMETRY_RTOL: f64 = 1e-12;

/// Why [`lyap`] could not solve `A X + X Aᵀ + Q = 0`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LyapunovError {
    /// `A` is not square.
    #[error("A must be square, got {rows}x{cols}")]
    NotSquare {
        /// Rows of `A`.
        rows: usize,
        /// Columns of `A`.
        cols: usize,
    },
    /// `Q` does not have the shape of `A`.
    #[error("Q is {rows}x{cols} but A is {n}x{n}")]
    ShapeMismatch {
        /// The order of `A`.
        n: usize,
        /// Rows of `Q`.
        rows: usize,
        /// Columns of `Q`.
        cols: usize,
    },
    /// An input entry is NaN or infinite.
    #[error("{matrix} has the non-finite entry {value} at ({row}, {col})")]
    NonFinite {
        /// `"A"` or `"Q"`.
        matrix: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The entry itself.
        value: f64,
    },
    /// Two eigenvalues of `A` sum to (nearly) zero, so the linear map
    /// `X ↦ A X + X Aᵀ` is singular (e.g. `A` has an eigenvalue on the
    /// imaginary axis, or a pair `±λ`).
    #[error(
        "singular Lyapunov equation: eigenvalues {lambda_i} and {lambda_j} of A sum to \
         {sum_abs:e} in modulus (tolerance {tolerance:e})"
    )]
    Singular {
        /// The first eigenvalue.
        lambda_i: C64,
        /// The second eigenvalue.
        lambda_j: C64,
        /// `|λi + λj|`.
        sum_abs: f64,
        /// The threshold it fell below, `1e-12 ‖A‖_F`.
        tolerance: f64,
    },
    /// The real Schur decomposition of `A` did not converge.
    #[error("the real Schur decomposition of A did not converge within {iterations} QR sweeps")]
    SchurFailed {
        /// The sweep budget that was exhausted.
        iterations: usize,
    },
}

/// Solves the continuous Lyapunov equation `A X + X Aᵀ + Q = 0` for `X`
/// (the paper's Eq. (60) with `A = A_s − B_s K_sf`).
///
/// Bartels–Stewart on the real Schur form of `A`; `Q` need not be symmetric,
/// but when it is (to 1e-12 relative) the returned `X` is exactly symmetric.
/// For stable `A` and positive semidefinite `Q`, `X` is the controllability
/// Gramian-like integral `∫ e^{At} Q e^{Aᵀt} dt`.
///
/// # Errors
///
/// [`LyapunovError::NotSquare`], [`LyapunovError::ShapeMismatch`] and
/// [`LyapunovError::NonFinite`] for bad input; [`LyapunovError::Singular`]
/// when eigenvalues of `A` satisfy `λi + λj ≈ 0`;
/// [`LyapunovError::SchurFailed`] if the eigenvalue iteration does not
/// converge.
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
    let (n, cols) = a.shape();
    if n != cols {
        return Err(LyapunovError::NotSquare { rows: n, cols });
    }
    if q.shape() != (n, n) {
        return Err(LyapunovError::ShapeMismatch { n, rows: q.nrows(), cols: q.ncols() });
    }
    check_finite("A", a)?;
    check_finite("Q", q)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }

    let schur = real_schur(a).ok_or(LyapunovError::SchurFailed { iterations: schur_budget(n) })?;
    check_nonsingular(&schur, a.norm())?;

    let c = schur.u.transpose() * q * &schur.u;
    let y = solve_quasi_triangular(&schur, &c)?;
    let mut x = &schur.u * y * schur.u.transpose();

    let q_norm = q.norm();
    if (q - q.transpose()).norm() <= SYMMETRY_RTOL * q_norm {
        x = (&x + x.transpose()) * 0.5;
    }
    Ok(x)
}

/// The relative residual of `A X + X Aᵀ + Q = 0`,
/// `‖A X + X Aᵀ + Q‖_F / (2 ‖A‖_F ‖X‖_F + ‖Q‖_F)`.
///
/// Returns `NaN` when the shapes do not fit (so that any `residual < tol`
/// test fails), and `0` for the all-zero problem.
pub fn residual(a: &DMatrix<f64>, x: &DMatrix<f64>, q: &DMatrix<f64>) -> f64 {
    let n = a.nrows();
    if a.ncols() != n || x.shape() != (n, n) || q.shape() != (n, n) {
        return f64::NAN;
    }
    let r = a * x + x * a.transpose() + q;
    let den = 2.0 * a.norm() * x.norm() + q.norm();
    let num = r.norm();
    if num == 0.0 { 0.0 } else { num / den }
}

/// A real Schur decomposition `A = U T Uᵀ` with the diagonal block
/// structure of `T` made explicit.
pub(crate) struct RealSchur {
    /// The orthogonal factor `U`.
    pub u: DMatrix<f64>,
    /// The quasi-upper-triangular factor `T`.
    pub t: DMatrix<f64>,
    /// `(start, size)` of each diagonal block of `T`, size 1 or 2, in order.
    pub blocks: Vec<(usize, usize)>,
}

impl RealSchur {
    /// The eigenvalues of the diagonal block `(start, size)` of `T`.
    pub fn block_eigenvalues(&self, (s, size): (usize, usize)) -> Vec<C64> {
        if size == 1 {
            return vec![C64::new(self.t[(s, s)], 0.0)];
        }
        let (p, q) = eigenvalues_2x2(self.t[(s, s)], self.t[(s, s + 1)], self.t[(s + 1, s)], self.t[(s + 1, s + 1)]);
        vec![p, q]
    }

    /// All eigenvalues of `A`, block by block (complex pairs adjacent).
    pub fn eigenvalues(&self) -> Vec<C64> {
        self.blocks.iter().flat_map(|&b| self.block_eigenvalues(b)).collect()
    }
}

/// The QR-sweep budget given to nalgebra's Schur iteration for order `n`.
fn schur_budget(n: usize) -> usize {
    100 * n.max(10)
}

/// The real Schur form of the square matrix `a`, or `None` if the QR
/// iteration did not converge (or left a block larger than 2x2).
pub(crate) fn real_schur(a: &DMatrix<f64>) -> Option<RealSchur> {
    let n = a.nrows();
    if n == 0 || a.ncols() != n || a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let schur = a.clone().try_schur(f64::EPSILON, schur_budget(n))?;
    let (u, mut t) = schur.unpack();
    let mut blocks = Vec::new();
    let mut i = 0;
    while i < n {
        let size = if i + 1 < n && t[(i + 1, i)] != 0.0 { 2 } else { 1 };
        if size == 2 && i + 2 < n && t[(i + 2, i + 1)] != 0.0 {
            return None;
        }
        blocks.push((i, size));
        i += size;
    }
    // Everything below the block diagonal is zero in exact arithmetic; make it so.
    for &(s, size) in &blocks {
        for r in s + size..n {
            for c in s..s + size {
                t[(r, c)] = 0.0;
            }
        }
    }
    if u.iter().chain(t.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    Some(RealSchur { u, t, blocks })
}

/// The eigenvalues of a real matrix (complex pairs adjacent), or `None` if
/// the Schur iteration fails.
pub(crate) fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<C64>> {
    if a.nrows() == 0 {
        return Some(Vec::new());
    }
    real_schur(a).map(|s| s.eigenvalues())
}

/// Eigenvalues of `[[a, b], [c, d]]`, robust to a discriminant of either
/// sign (nalgebra's own routine returns NaN for a slightly positive one).
fn eigenvalues_2x2(a: f64, b: f64, c: f64, d: f64) -> (C64, C64) {
    let mean = 0.5 * (a + d);
    let half_diff = 0.5 * (a - d);
    let disc = half_diff * half_diff + b * c;
    if disc >= 0.0 {
        let root = disc.sqrt();
        // λ1 = mean ± root, picked to avoid cancellation; λ2 = det / λ1.
        let l1 = if mean >= 0.0 { mean + root } else { mean - root };
        let det = a * d - b * c;
        let l2 = if l1 != 0.0 { det / l1 } else { mean - (l1 - mean) };
        (C64::new(l1, 0.0), C64::new(l2, 0.0))
    } else {
        let im = (-disc).sqrt();
        (C64::new(mean, im), C64::new(mean, -im))
    }
}

fn check_finite(matrix: &'static str, m: &DMatrix<f64>) -> Result<(), LyapunovError> {
    for col in 0..m.ncols() {
        for row in 0..m.nrows() {
            let value = m[(row, col)];
            if !value.is_finite() {
                return Err(LyapunovError::NonFinite { matrix, row, col, value });
            }
        }
    }
    Ok(())
}

/// Fails with [`LyapunovError::Singular`] for the closest pair `λi + λj ≈ 0`.
fn check_nonsingular(schur: &RealSchur, a_norm: f64) -> Result<(), LyapunovError> {
    let tolerance = SINGULAR_RTOL * a_norm;
    let lambdas = schur.eigenvalues();
    let mut worst: Option<(f64, C64, C64)> = None;
    for (i, &li) in lambdas.iter().enumerate() {
        for &lj in &lambdas[i..] {
            let sum_abs = (li + lj).norm();
            if worst.is_none_or(|(w, _, _)| sum_abs < w) {
                worst = Some((sum_abs, li, lj));
            }
        }
    }
    match worst {
        Some((sum_abs, lambda_i, lambda_j)) if sum_abs <= tolerance => {
            Err(LyapunovError::Singular { lambda_i, lambda_j, sum_abs, tolerance })
        }
        _ => Ok(()),
    }
}

/// Solves `T Y + Y Tᵀ = −C` for quasi-upper-triangular `T`.
///
/// Block column `j` (from the last) satisfies
/// `T Y_j + Y_j T_jjᵀ = −C_j − Σ_{k>j} Y_k T_jkᵀ`, and that in turn is
/// back-substituted block row by block row:
/// `T_ii Y_ij + Y_ij T_jjᵀ = F_ij − Σ_{k>i} T_ik Y_kj`.
fn solve_quasi_triangular(schur: &RealSchur, c: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
    let t = &schur.t;
    let n = t.nrows();
    let mut y = DMatrix::<f64>::zeros(n, n);
    for &(j0, q) in schur.blocks.iter().rev() {
        let after_j = j0 + q;
        let mut rhs = -c.columns(j0, q).into_owned();
        if after_j < n {
            rhs -= y.columns(after_j, n - after_j) * t.view((j0, after_j), (q, n - after_j)).transpose();
        }
        let tjj = t.view((j0, j0), (q, q));
        for &(i0, p) in schur.blocks.iter().rev() {
            let after_i = i0 + p;
            let mut f = rhs.rows(i0, p).into_owned();
            if after_i < n {
                f -= t.view((i0, after_i), (p, n - after_i)) * y.view((after_i, j0), (n - after_i, q));
            }
            let tii = t.view((i0, i0), (p, p));
            // Kronecker form of T_ii Z + Z T_jjᵀ = F: (I_q ⊗ T_ii + T_jj ⊗ I_p) vec Z = vec F.
            let size = p * q;
            let mut m = [[0.0; 4]; 4];
            let mut v = [0.0; 4];
            for cz in 0..q {
                for rz in 0..p {
                    let row = rz + p * cz;
                    v[row] = f[(rz, cz)];
                    for cz2 in 0..q {
                        for rz2 in 0..p {
                            let col = rz2 + p * cz2;
                            let mut e = 0.0;
                            if cz == cz2 {
                                e += tii[(rz, rz2)];
                            }
                            if rz == rz2 {
                                e += tjj[(cz, cz2)];
                            }
                            m[row][col] = e;
                        }
                    }
                }
            }
            let z = solve_small(&mut m, &mut v, size).ok_or_else(|| {
                let li = schur.block_eigenvalues((i0, p))[0];
                let lj = schur.block_eigenvalues((j0, q))[0];
                LyapunovError::Singular {
                    lambda_i: li,
                    lambda_j: lj,
                    sum_abs: (li + lj).norm(),
                    tolerance: SINGULAR_RTOL * t.norm(),
                }
            })?;
            for cz in 0..q {
                for rz in 0..p {
                    y[(i0 + rz, j0 + cz)] = z[rz + p * cz];
                }
            }
        }
    }
    Ok(y)
}

/// Gaussian elimination with complete pivoting on the leading `k x k` part
/// of `m` (k <= 4); `None` if a pivot vanishes (relative to `max |m|`).
fn solve_small(m: &mut [[f64; 4]; 4], v: &mut [f64; 4], k: usize) -> Option<[f64; 4]> {
    let scale = m.iter().take(k).flat_map(|r| r.iter().take(k)).fold(0.0_f64, |s, e| s.max(e.abs()));
    let tiny = 4.0 * f64::EPSILON * scale;
    let mut perm = [0, 1, 2, 3];
    for col in 0..k {
        let (mut pr, mut pc, mut best) = (col, col, -1.0);
        for (r, row) in m.iter().enumerate().take(k).skip(col) {
            for (c, e) in row.iter().enumerate().take(k).skip(col) {
                if e.abs() > best {
                    (pr, pc, best) = (r, c, e.abs());
                }
            }
        }
        if best <= tiny || best == 0.0 {
            return None;
        }
        m.swap(col, pr);
        v.swap(col, pr);
        for row in m.iter_mut() {
            row.swap(col, pc);
        }
        perm.swap(col, pc);
        let (upper, lower) = m.split_at_mut(col + 1);
        let pivot_row = &upper[col];
        for (r, row) in lower.iter_mut().enumerate().take(k - col - 1) {
            let factor = row[col] / pivot_row[col];
            if factor != 0.0 {
                for (e, &pe) in row.iter_mut().zip(pivot_row).take(k).skip(col) {
                    *e -= factor * pe;
                }
                v[col + 1 + r] -= factor * v[col];
            }
        }
    }
    let mut w = [0.0; 4];
    for r in (0..k).rev() {
        let tail: f64 = (r + 1..k).map(|c| m[r][c] * w[c]).sum();
        w[r] = (v[r] - tail) / m[r][r];
    }
    let mut z = [0.0; 4];
    for (&p, &wi) in perm.iter().zip(&w).take(k) {
        z[p] = wi;
    }
    Some(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, data: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, data)
    }

    #[test]
    fn complex_pairs_and_nonsymmetric_q() {
        // Two complex pairs and a real eigenvalue in a non-normal matrix.
        let a = m(
            5,
            5,
            &[
                -0.5, 3.0, 0.2, 1.0, 0.0, //
                -3.0, -0.5, 0.0, 2.0, 1.0, //
                0.1, 0.0, -1.0, 5.0, 0.3, //
                0.0, 0.0, -5.0, -1.0, 0.0, //
                1.0, 2.0, 0.0, 0.0, -2.0,
            ],
        );
        let q = DMatrix::from_fn(5, 5, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let x = lyap(&a, &q).unwrap();
        let r = residual(&a, &x, &q);
        assert!(r < 1e-14, "residual {r:e}");
    }

    #[test]
    fn singular_equation_names_the_eigenvalues() {
        // Eigenvalues ±2i: λ + λ̄ = 0.
        let a = m(2, 2, &[0.0, 2.0, -2.0, 0.0]);
        match lyap(&a, &DMatrix::identity(2, 2)) {
            Err(LyapunovError::Singular { lambda_i, lambda_j, .. }) => {
                assert!((lambda_i.im.abs() - 2.0).abs() < 1e-12 && (lambda_i + lambda_j).norm() < 1e-12);
            }
            other => panic!("expected Singular, got {other:?}"),
        }
        // Eigenvalues 1 and -1.
        let a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        assert!(matches!(lyap(&a, &DMatrix::identity(2, 2)), Err(LyapunovError::Singular { .. })));
    }

    #[test]
    fn bad_input() {
        let a = DMatrix::<f64>::zeros(2, 3);
        assert_eq!(lyap(&a, &DMatrix::zeros(2, 2)), Err(LyapunovError::NotSquare { rows: 2, cols: 3 }));
        let a = -DMatrix::<f64>::identity(2, 2);
        assert_eq!(lyap(&a, &DMatrix::zeros(3, 3)), Err(LyapunovError::ShapeMismatch { n: 2, rows: 3, cols: 3 }));
        let mut q = DMatrix::<f64>::identity(2, 2);
        q[(1, 0)] = f64::NAN;
        assert!(matches!(lyap(&a, &q), Err(LyapunovError::NonFinite { matrix: "Q", row: 1, col: 0, .. })));
        assert!(residual(&a, &DMatrix::zeros(3, 3), &q).is_nan());
        assert_eq!(lyap(&DMatrix::zeros(0, 0), &DMatrix::zeros(0, 0)), Ok(DMatrix::zeros(0, 0)));
    }

    #[test]
    fn eigenvalues_2x2_either_discriminant() {
        // nalgebra issue #655: a slightly positive discriminant.
        let (p, q) = eigenvalues_2x2(2.5000002, -1.4999999, -1.4999999, 2.4999998);
        assert!((p.re - 3.9999999).abs() < 1e-9 && (q.re - 1.0000001).abs() < 1e-9);
        assert!(p.im == 0.0 && q.im == 0.0);
        let (p, q) = eigenvalues_2x2(1.0, -4.0, 1.0, 1.0);
        assert!((p - C64::new(1.0, 2.0)).norm() < 1e-15 && (q - C64::new(1.0, -2.0)).norm() < 1e-15);
    }
}
