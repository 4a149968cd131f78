//! The crossing direction `ds/dtau` at a simple root on the imaginary axis,
//! by Lemma 2 (Eq. 33) of the paper, after Bindolino and Mantegazza:
//!
//! `ds/dtau = -(u^H (dDelta/dtau) v) / (u^H (dDelta/ds) v)`,
//!
//! where `Delta(s, tau) v = 0` and `u^H Delta(s, tau) = 0` (the right and
//! left null vectors of `Delta(i omega, tau)`). For the second-order loop
//! `Delta(s) = M s^2 + C s + K + K_d e^{-s tau}` (Eq. 30),
//! `dDelta/dtau = -s K_d e^{-s tau}` and
//! `dDelta/ds = 2 M s + C - tau K_d e^{-s tau}` (Eq. 34); for the first-order
//! `Delta(s) = s I - A0 - A1 e^{-s tau}`, `dDelta/dtau = s A1 e^{-s tau}` and
//! `dDelta/ds = I + tau A1 e^{-s tau}`.
//!
//! `Re ds/dtau` has the same sign for every `tau_l` of one family (root
//! tendency invariance, reference §2 method 2), but its size depends on `l`.

use nalgebra::{DMatrix, DVector};

use super::CriticalError;
use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::C64;

/// Relative size of the second-smallest singular value below which the root
/// counts as multiple.
const SIMPLE_TOLERANCE: f64 = 1e-8;

/// `ds/dtau` (Eq. 34) of `M q'' + C q' + K q + K_d q(t - tau) = 0` at the
/// root `s = i omega`, delay `tau`.
pub fn second_order(system: &DelayedSecondOrder, omega: f64, tau: f64) -> Result<C64, CriticalError> {
    let s = C64::new(0.0, omega);
    let e = (-s * tau).exp();
    let c = |m: &DMatrix<f64>| m.map(C64::from);
    let (m, d, k, kd) = (c(&system.mass), c(&system.damping), c(&system.stiffness), c(&system.delayed_stiffness));
    let delta = &m * (s * s) + &d * s + &k + &kd * e;
    let d_tau = &kd * (-s * e);
    let d_s = &m * (s * 2.0) + &d - &kd * (e * tau);
    let scale = omega * omega * m.norm() + omega * d.norm() + k.norm() + kd.norm();
    lemma2(delta, &d_tau, &d_s, scale, omega, tau)
}

/// `ds/dtau` of `x' = A0 x + A1 x(t - tau)` at the root `s = i omega`.
pub fn first_order(a0: &DMatrix<f64>, a1: &DMatrix<f64>, omega: f64, tau: f64) -> Result<C64, CriticalError> {
    let n = a0.nrows();
    let s = C64::new(0.0, omega);
    let e = (-s * tau).exp();
    let (a0, a1) = (a0.map(C64::from), a1.map(C64::from));
    let identity = DMatrix::<C64>::identity(n, n);
    let delta = &identity * s - &a0 - &a1 * e;
    let d_tau = &a1 * (s * e);
    let d_s = &identity + &a1 * (e * tau);
    let scale = omega + a0.norm() + a1.norm();
    lemma2(delta, &d_tau, &d_s, scale, omega, tau)
}

/// Eq. (33). The singular values of `delta` decide that the root is simple;
/// the null vectors come from two steps of inverse iteration on the LU
/// factors of `delta` and `delta^H`, not from the SVD: nalgebra's complex SVD
/// loses accuracy in its singular vectors when a singular value is tiny
/// (dimforge/nalgebra#1172; measured here: `|U S V^H - Delta|` of 4e-4 on
/// oracle O4), which is exactly the case at a root.
fn lemma2(
    delta: DMatrix<C64>,
    d_tau: &DMatrix<C64>,
    d_s: &DMatrix<C64>,
    scale: f64,
    omega: f64,
    tau: f64,
) -> Result<C64, CriticalError> {
    let multiple = CriticalError::MultipleRoot { tau, omega };
    let mut sv: Vec<f64> = delta.singular_values().iter().copied().collect();
    sv.sort_by(f64::total_cmp);
    if sv.get(1).is_some_and(|second| *second <= SIMPLE_TOLERANCE * scale) {
        return Err(multiple);
    }
    let (Some(right), Some(left)) = (null_vector(&delta, scale), null_vector(&delta.adjoint(), scale)) else {
        return Err(multiple);
    };
    let numerator = (left.adjoint() * d_tau * &right)[(0, 0)];
    let denominator = (left.adjoint() * d_s * &right)[(0, 0)];
    if !(denominator.norm() > 1e-12 * d_s.norm()) {
        return Err(multiple);
    }
    Ok(-numerator / denominator)
}

/// A unit vector `v` with `a v ~ 0` for a numerically singular `a`, by two
/// steps of inverse iteration from a fixed generic start (shifted by a
/// rounding-sized multiple of the identity if `a` is exactly singular).
pub(crate) fn null_vector(a: &DMatrix<C64>, scale: f64) -> Option<DVector<C64>> {
    let n = a.nrows();
    let lu = a.clone().lu();
    let shifted = (a + DMatrix::<C64>::identity(n, n) * C64::from(1e-14 * scale)).lu();
    let solve = |b: &DVector<C64>| lu.solve(b).or_else(|| shifted.solve(b));
    let mut v = DVector::from_fn(n, |j, _| C64::new(1.0, 0.3 + 0.1 * j as f64));
    for _ in 0..2 {
        v = solve(&v)?;
        let norm = v.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        v /= C64::from(norm);
    }
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_vectors_of_a_singular_matrix() {
        let c = |re: f64, im: f64| C64::new(re, im);
        // Rank 2: the third column is the sum of the first two.
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[
                c(1.0, 1.0),
                c(2.0, 0.0),
                c(3.0, 1.0),
                c(0.0, -1.0),
                c(1.0, 2.0),
                c(1.0, 1.0),
                c(4.0, 0.0),
                c(-1.0, 0.5),
                c(3.0, 0.5),
            ],
        );
        let v = null_vector(&a, a.norm()).expect("null vector");
        let u = null_vector(&a.adjoint(), a.norm()).expect("left null vector");
        assert!((&a * &v).norm() < 1e-14 * a.norm());
        assert!((u.adjoint() * &a).norm() < 1e-14 * a.norm());
    }

    #[test]
    fn scalar_delay_equation_direction() {
        // x' = -x(t - tau), Delta = s + e^{-s tau}: the root s = i at
        // tau = pi / 2 has ds/dtau = s e / (1 - tau e), e = e^{-s tau} = -i,
        // with positive real part (the first loss of stability).
        let (a0, a1) = (DMatrix::zeros(1, 1), DMatrix::from_element(1, 1, -1.0));
        let (omega, tau) = (1.0, std::f64::consts::FRAC_PI_2);
        let ds = first_order(&a0, &a1, omega, tau).expect("simple root");
        let s = C64::new(0.0, omega);
        let e = (-s * tau).exp();
        let exact = -(s * -e) / (C64::from(1.0) - e * tau);
        assert!((ds - exact).norm() < 1e-14 && ds.re > 0.0, "{ds} vs {exact}");
    }
}
