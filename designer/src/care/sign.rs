//! The matrix sign function of the Hamiltonian and the stabilizing
//! solution read off its stable invariant subspace.

use nalgebra::DMatrix;

use super::*;

/// `sign(H)` for `H = [[A, −G], [−Q, −Aᵀ]]` by the scaled Newton iteration.
pub(super) fn sign_of_hamiltonian(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>, CareError> {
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
pub(super) fn matrix_sign(z0: &DMatrix<f64>) -> Result<DMatrix<f64>, CareError> {
    let dim = z0.nrows() as f64;
    let mut z = z0.clone();
    let mut scaling = true;
    let mut previous = f64::INFINITY;
    let breakdown =
        |iterations, last_change| CareError::NoConvergence { stage: "matrix sign iteration", iterations, last_change };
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
pub(super) fn diagnose_hamiltonian(h: &DMatrix<f64>) -> Option<CareError> {
    let eigs = lyapunov::eigenvalues(h)?;
    let closest = eigs.into_iter().min_by(|p, q| p.re.abs().total_cmp(&q.re.abs()))?;
    (closest.re.abs() <= AXIS_RTOL * h.norm())
        .then_some(CareError::HamiltonianImaginaryEigenvalue { eigenvalue: closest })
}

/// `X` from `[W12; W22 + I] X = −[W11 + I; W21]` by least squares (QR).
pub(super) fn stable_subspace_solution(w: &DMatrix<f64>, n: usize) -> Result<DMatrix<f64>, CareError> {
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
