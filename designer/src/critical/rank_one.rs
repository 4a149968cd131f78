//! The exact crossing frequencies of an undamped loop with a rank-one
//! delayed term (single input, §3.2 Eqs. 37-42; reference §2, "Structural
//! facts for PDP").
//!
//! With `C = 0` and `s = i omega`, the crossing condition of Eq. (37) reads
//! `det(P(omega) + z K_d) = 0` with the real matrix `P(omega) = K - omega^2 M`
//! and `z = e^{-i omega tau}`. When `rank K_d = 1` the determinant is affine
//! in `z`, `det P + z b(omega)`, with real coefficients, so a root on the
//! unit circle has `z = +1` or `z = -1` exactly:
//!
//! * `z = +1` (`theta = 0` in Eq. 42): `det(K + K_d - omega^2 M) = 0`, so
//!   `omega^2` is a generalized eigenvalue of `(K + K_d, M)` and
//!   `tau = 2 l pi / omega`, `l >= 1` (`l = 0` is the paper's `tau = 0`);
//! * `z = -1` (`theta = pi`): `omega^2` is a generalized eigenvalue of
//!   `(K - K_d, M)` and `tau = (2 l + 1) pi / omega`, `l >= 0`.
//!
//! The product of the two determinants is the paper's `F(omega)` (Eq. 40)
//! up to a constant; computing its roots as eigenvalues replaces the
//! elimination of Eq. (39), whose explicit polynomial coefficients are
//! ill-conditioned. Only real positive `omega^2` give crossings; `omega = 0`
//! would be a root at `s = 0`, present for every delay iff `det(K + K_d) = 0`,
//! which is reported as [`CriticalError::RootAtZero`].

use std::f64::consts::PI;

use nalgebra::DMatrix;

use super::{CriticalError, Family};
use crate::closed_loop::DelayedSecondOrder;

/// Relative singular-value threshold below which `K_d`'s rank is not counted.
const RANK_TOLERANCE: f64 = 1e-11;

/// Relative residual `sigma_min(P(omega) + z K_d)` a crossing must reach.
const RESIDUAL_TOLERANCE: f64 = 1e-10;

/// The number of singular values of `m` above `1e-11` times the largest.
pub fn numerical_rank(m: &DMatrix<f64>) -> usize {
    let sv = m.clone().svd(false, false).singular_values;
    let largest = sv.max();
    if !(largest > 0.0) {
        return 0;
    }
    sv.iter().filter(|v| **v > RANK_TOLERANCE * largest).count()
}

/// The crossing families `(phi, omega)` with `phi` in `{0, pi}` of an
/// undamped system with `rank K_d = 1` (the caller checks both).
pub fn families(system: &DelayedSecondOrder) -> Result<Vec<Family>, CriticalError> {
    let (m, k, kd) = (&system.mass, &system.stiffness, &system.delayed_stiffness);
    let scale = norm2(k) + norm2(kd);
    let at_zero = k + kd;
    let ratio = at_zero.clone().svd(false, false).singular_values.min() / scale.max(f64::MIN_POSITIVE);
    if ratio <= 1e-12 {
        return Err(CriticalError::RootAtZero { ratio });
    }
    let plus = positive_real_eigenvalues(&at_zero, m)?;
    let minus = positive_real_eigenvalues(&(k - kd), m)?;
    // omega^2 in both spectra: det P = b = 0, so i omega is a root for every z.
    for &a in &plus {
        if minus.iter().any(|&b| (a - b).abs() <= 1e-9 * a.max(b)) {
            return Err(CriticalError::FixedImaginaryRoot { omega: a.sqrt() });
        }
    }
    let residual = |omega2: f64, z: f64| {
        let p = k - m * omega2 + kd * z;
        p.svd(false, false).singular_values.min() / (scale + omega2 * norm2(m))
    };
    let mut families: Vec<Family> = plus
        .iter()
        .filter(|&&w2| residual(w2, 1.0) <= RESIDUAL_TOLERANCE)
        .map(|&w2| Family { phi: 0.0, omega: w2.sqrt() })
        .chain(
            minus
                .iter()
                .filter(|&&w2| residual(w2, -1.0) <= RESIDUAL_TOLERANCE)
                .map(|&w2| Family { phi: PI, omega: w2.sqrt() }),
        )
        .collect();
    families.sort_by(|a, b| a.omega.total_cmp(&b.omega).then(a.phi.total_cmp(&b.phi)));
    families.dedup_by(|a, b| a.phi == b.phi && (a.omega - b.omega).abs() <= 1e-12 * b.omega);
    Ok(families)
}

/// The real positive generalized eigenvalues `lambda` of `A v = lambda M v`.
///
/// For symmetric `M` (positive definite) this is `L^-1 A L^-T` with
/// `M = L L^T`, solved by the symmetric eigensolver when `A` is symmetric
/// too; otherwise the eigenvalues of `M^-1 A`, keeping those whose imaginary
/// part is rounding (a split double eigenvalue), which the residual test in
/// [`families`] then confirms.
fn positive_real_eigenvalues(a: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<Vec<f64>, CriticalError> {
    let symmetric = |x: &DMatrix<f64>| (x - x.transpose()).norm() <= 1e-14 * x.norm();
    let cholesky = if symmetric(m) { m.clone().cholesky() } else { None };
    let reduced = match cholesky {
        Some(c) => {
            let l = c.l();
            let x = l.solve_lower_triangular(a).ok_or(CriticalError::SingularMass)?;
            l.solve_lower_triangular(&x.transpose()).ok_or(CriticalError::SingularMass)?.transpose()
        }
        None => m.clone().lu().solve(a).ok_or(CriticalError::SingularMass)?,
    };
    let values: Vec<(f64, f64)> = if symmetric(&reduced) {
        let s = (&reduced + reduced.transpose()) * 0.5;
        s.symmetric_eigen().eigenvalues.iter().map(|v| (*v, 0.0)).collect()
    } else {
        let size = reduced.nrows();
        let schur = nalgebra::linalg::Schur::try_new(reduced, f64::EPSILON, 1000 * size.max(10))
            .ok_or(CriticalError::EigenNoConvergence { phi: 0.0 })?;
        schur.complex_eigenvalues().iter().map(|v| (v.re, v.im)).collect()
    };
    let scale = values.iter().map(|(re, im)| re.hypot(*im)).fold(0.0, f64::max);
    Ok(values
        .into_iter()
        .filter(|(re, im)| im.abs() <= 1e-7 * scale && *re > 1e-13 * scale)
        .map(|(re, _)| re)
        .collect())
}

/// Spectral norm.
fn norm2(m: &DMatrix<f64>) -> f64 {
    m.clone().svd(false, false).singular_values.max()
}
