//! Input checks of [`super::care`]: shapes, finiteness, R > 0, Q >= 0, and
//! stabilizability / detectability of every mode that needs it.

use nalgebra::{Cholesky, DMatrix, Dyn, SymmetricEigen};

use super::*;

pub(super) fn check_shapes(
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

pub(super) fn check_finite(matrix: &'static str, m: &DMatrix<f64>) -> Result<(), CareError> {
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

pub(super) fn relative_asymmetry(m: &DMatrix<f64>) -> f64 {
    let norm = m.norm();
    if norm == 0.0 { 0.0 } else { (m - m.transpose()).norm() / norm }
}

/// The eigenvalues of the symmetric part of `m`.
pub(super) fn symmetric_eigenvalues(m: &DMatrix<f64>, name: &'static str) -> Result<Vec<f64>, CareError> {
    Ok(symmetric_eigen(m, name)?.eigenvalues.iter().copied().collect())
}

pub(super) fn symmetric_eigen(m: &DMatrix<f64>, name: &'static str) -> Result<SymmetricEigen<f64, Dyn>, CareError> {
    let iterations = 100 * m.nrows().max(10);
    let stage = match name {
        "Q" => "symmetric eigensolver on Q",
        "R" => "symmetric eigensolver on R",
        _ => "symmetric eigensolver on X",
    };
    SymmetricEigen::try_new((m + m.transpose()) * 0.5, f64::EPSILON, iterations).ok_or(CareError::NoConvergence {
        stage,
        iterations,
        last_change: f64::NAN,
    })
}

/// `R` symmetric positive definite; returns the Cholesky factor of its
/// symmetric part.
pub(super) fn check_r(r: &DMatrix<f64>) -> Result<Cholesky<f64, Dyn>, CareError> {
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
pub(super) fn check_q(q: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), CareError> {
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
pub(super) fn check_modes(a: &DMatrix<f64>, b: &DMatrix<f64>, q_half: &DMatrix<f64>) -> Result<(), CareError> {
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

pub(super) fn smallest_singular_value(m: DMatrix<C64>) -> Result<f64, CareError> {
    let iterations = 100 * m.nrows().max(m.ncols()).max(10);
    let svd = m.try_svd(false, false, f64::EPSILON, iterations).ok_or(CareError::NoConvergence {
        stage: "SVD of a PBH matrix",
        iterations,
        last_change: f64::NAN,
    })?;
    Ok(svd.singular_values.iter().copied().fold(f64::INFINITY, f64::min))
}
