//! Padé approximation of the delay, an optional cheaper and **approximate**
//! way to the characteristic roots (the paper's remark after Fig. 6, §4.2,
//! citing its Ref. [24]).
//!
//! The characteristic equation of `M q'' + C q' + K q + K_d q(t - tau) = 0`,
//! `det(M s^2 + C s + K + K_d e^{-s tau}) = 0`, is transcendental. With the
//! `[m/m]` Padé approximant `e^{-x} ≈ P(x) / Q(x)` it becomes the polynomial
//! eigenproblem
//!
//! `Delta_P(s) = (M s^2 + C s + K) Q(s tau) + K_d P(s tau)`, of degree `m + 2`,
//!
//! whose `n (m + 2)` roots are approximations only: the rightmost-root
//! error falls from about `0.5` at `m = 1` to about `1e-12` at `m = 8` for
//! the PDP mode of reference oracle O11, the approximation is reliable only
//! while `|s tau| ≲ 2 m`, and every order adds `m` spurious roots (roots
//! of the approximation that approximate no root of the delay equation).
//! When `K_d` has rank `r < n`, as for the paper's single-input designs,
//! the `m` zeros of `Q(s tau)` are themselves roots, `n - r` times each.
//! Use these roots as Newton seeds on the exact characteristic matrix,
//! never as the answer; the exact engine is [`crate::spectrum`].
//!
//! ```
//! use designer::pade::pade_coefficients;
//! // python-control's pade(1, 3): num [-1, 12, -60, 120], den [1, 12, 60, 120].
//! let (p, q) = pade_coefficients(3);
//! for (k, want) in [120.0, 60.0, 12.0, 1.0].iter().enumerate() {
//!     assert!((q[k] * 120.0 - want).abs() < 1e-12);
//!     assert!((p[k] * 120.0 - want * if k % 2 == 0 { 1.0 } else { -1.0 }).abs() < 1e-12);
//! }
//! ```

use nalgebra::DMatrix;

use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::C64;

/// The `[m/m]` Padé approximant of `e^{-x}`: `(P, Q)` with coefficients in
/// ascending powers of `x`, normalized to `P(0) = Q(0) = 1`, and `Q(x) = P(-x)`:
///
/// `Q(x) = sum_k c_k x^k`, `c_k = (2m - k)! m! / ((2m)! k! (m - k)!)`,
/// so that `e^{-x} Q(x) - P(x) = O(x^{2m+1})`. For `m = 0` both are `[1]`.
pub fn pade_coefficients(order: usize) -> (Vec<f64>, Vec<f64>) {
    let m = order;
    let mut q = Vec::with_capacity(m + 1);
    let mut c = 1.0;
    for k in 0..=m {
        q.push(c);
        // c_{k+1} / c_k = (m - k) / ((2m - k)(k + 1)).
        if k < m {
            c *= (m - k) as f64 / ((2 * m - k) as f64 * (k + 1) as f64);
        }
    }
    let p = q.iter().enumerate().map(|(k, c)| if k % 2 == 0 { *c } else { -c }).collect();
    (p, q)
}

/// Why no Padé roots could be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PadeError {
    /// A matrix is not square of the size of `M`, an entry is not finite, or the delay is negative or not finite.
    #[error("the system has mismatched shapes, a non-finite entry, or a bad delay")]
    BadInput,
    /// The leading coefficient `M q_m tau^m` is singular, i.e. so is `M`.
    #[error("the mass matrix is singular")]
    SingularMass,
    /// The QR iteration on the companion matrix (size given) did not converge.
    #[error("the eigenvalue iteration did not converge (companion size {0})")]
    NoConvergence(usize),
}

/// APPROXIMATE characteristic roots of `M s^2 + C s + K + K_d e^{-s tau}`
/// (the system's own `tau`), with `e^{-s tau}` replaced by the `[m/m]`
/// Padé approximant `P(s tau) / Q(s tau)` of [`pade_coefficients`]: all
/// `n (m + 2)` roots of the polynomial eigenproblem
///
/// `(M s^2 + C s + K) Q(s tau) + K_d P(s tau) = 0`,
///
/// sorted rightmost first (then by descending imaginary part). For
/// `tau = 0` the delay is exact (`P = Q = 1`) and the `2n` roots are exact.
///
/// Method: with `s = sigma y` and `sigma = (|A_0| / |A_{m+2}|)^{1/(m+2)}`
/// (balanced coefficients `A_j` of the matrix polynomial), the block
/// companion matrix of the monic polynomial in `y` (its leading coefficient
/// `M q_m tau^m` is invertible when `M` is) has size `n (m + 2)`; each
/// eigenvalue is then polished by Newton on `det Delta_P(s)`.
///
/// **Approximate:** every order adds `m` spurious roots (and, for `K_d` of
/// rank `r < n`, the zeros of `Q(s tau)` as roots `n - r` times each), and
/// accuracy is lost for `|s tau| ≳ 2 m` (see the module docs). Refine with
/// Newton on the exact `Delta(s)` before trusting any of them. Orders
/// above about 10 are ill-conditioned (MATLAB's `pade` warns likewise).
pub fn pade_roots(system: &DelayedSecondOrder, order: usize) -> Result<Vec<C64>, PadeError> {
    check(system)?;
    let m = if system.tau == 0.0 { 0 } else { order };
    let approx = Approximant::new(system, m);
    let coefficients = approx.coefficients();
    let degree = coefficients.len() - 1;
    let norm = |a: &DMatrix<f64>| a.norm();
    let sigma = (norm(&coefficients[0]) / norm(&coefficients[degree])).powf(1.0 / degree as f64);
    let sigma = if sigma.is_finite() && sigma > 0.0 { sigma } else { 1.0 };
    let scaled: Vec<DMatrix<f64>> = coefficients.iter().enumerate().map(|(j, a)| a * sigma.powi(j as i32)).collect();
    let lead = scaled[degree].clone().lu();
    let n = system.mass.nrows();
    let size = n * degree;
    let mut companion = DMatrix::zeros(size, size);
    for i in 0..degree - 1 {
        companion.view_mut((n * i, n * (i + 1)), (n, n)).fill_diagonal(1.0);
    }
    for (j, a) in scaled.iter().take(degree).enumerate() {
        let monic = lead.solve(a).ok_or(PadeError::SingularMass)?;
        companion.view_mut((n * (degree - 1), n * j), (n, n)).copy_from(&-monic);
    }
    if !companion.iter().all(|v| v.is_finite()) {
        return Err(PadeError::SingularMass);
    }
    let schur = nalgebra::linalg::Schur::try_new(companion, f64::EPSILON, 1000 * size.max(10))
        .ok_or(PadeError::NoConvergence(size))?;
    let mut roots: Vec<C64> = schur.complex_eigenvalues().iter().map(|y| approx.polish(y * sigma)).collect();
    roots.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    Ok(roots)
}

fn check(system: &DelayedSecondOrder) -> Result<(), PadeError> {
    let n = system.mass.nrows();
    let ok = |a: &DMatrix<f64>| a.shape() == (n, n) && a.iter().all(|v| v.is_finite());
    let good = n > 0
        && ok(&system.mass)
        && ok(&system.damping)
        && ok(&system.stiffness)
        && ok(&system.delayed_stiffness)
        && system.tau.is_finite()
        && system.tau >= 0.0;
    good.then_some(()).ok_or(PadeError::BadInput)
}

/// `Delta_P(s) = (M s^2 + C s + K) Q(s tau) + K_d P(s tau)` for one order.
struct Approximant<'a> {
    system: &'a DelayedSecondOrder,
    p: Vec<f64>,
    q: Vec<f64>,
}

impl<'a> Approximant<'a> {
    fn new(system: &'a DelayedSecondOrder, order: usize) -> Self {
        let (p, q) = pade_coefficients(order);
        Self { system, p, q }
    }

    /// Matrix coefficients `A_j` of `Delta_P(s) = sum_j A_j s^j`, `j = 0..=m+2`.
    fn coefficients(&self) -> Vec<DMatrix<f64>> {
        let s = self.system;
        let m = self.q.len() - 1;
        let n = s.mass.nrows();
        let mut a = vec![DMatrix::zeros(n, n); m + 3];
        for k in 0..=m {
            let tk = s.tau.powi(k as i32);
            a[k] += &s.stiffness * (self.q[k] * tk) + &s.delayed_stiffness * (self.p[k] * tk);
            a[k + 1] += &s.damping * (self.q[k] * tk);
            a[k + 2] += &s.mass * (self.q[k] * tk);
        }
        a
    }

    /// `Delta_P(s)` and `Delta_P'(s)`, with `P`, `Q` by Horner's rule.
    fn evaluate(&self, s: C64) -> (DMatrix<C64>, DMatrix<C64>) {
        let sys = self.system;
        let x = s * sys.tau;
        let (q, dq) = horner(&self.q, x);
        let (p, dp) = horner(&self.p, x);
        let c = |a: &DMatrix<f64>| a.map(C64::from);
        let (mm, cc, kk, kd) = (c(&sys.mass), c(&sys.damping), c(&sys.stiffness), c(&sys.delayed_stiffness));
        let quad = &mm * (s * s) + &cc * s + &kk;
        let dquad = &mm * (s * 2.0) + &cc;
        let delta = &quad * q + &kd * p;
        let slope = dquad * q + quad * (dq * sys.tau) + kd * (dp * sys.tau);
        (delta, slope)
    }

    /// Newton on `det Delta_P(s)`, `s <- s - 1 / tr(Delta_P^-1 Delta_P')`,
    /// from an eigenvalue; the eigenvalue itself is kept if Newton wanders
    /// off (a cluster) or does not settle.
    fn polish(&self, s0: C64) -> C64 {
        let mut s = s0;
        for _ in 0..8 {
            let (delta, slope) = self.evaluate(s);
            let Some(x) = delta.lu().solve(&slope) else { return s };
            let step = x.trace().inv();
            if !(step.re.is_finite() && step.im.is_finite()) {
                return s;
            }
            s -= step;
            if (s - s0).norm() > 1e-6 * (1.0 + s0.norm()) {
                return s0;
            }
            if step.norm() <= 1e-15 * (1.0 + s.norm()) {
                break;
            }
        }
        s
    }
}

/// `(p(x), p'(x))` for ascending coefficients.
fn horner(c: &[f64], x: C64) -> (C64, C64) {
    let mut value = C64::new(0.0, 0.0);
    let mut slope = C64::new(0.0, 0.0);
    for &ck in c.iter().rev() {
        slope = slope * x + value;
        value = value * x + ck;
    }
    (value, slope)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pade_horner_evaluates_value_and_slope() {
        // 1 + 2x + 3x^2 at x = i: value -2 + 2i, slope 2 + 6i.
        let (v, d) = horner(&[1.0, 2.0, 3.0], C64::new(0.0, 1.0));
        assert_eq!((v, d), (C64::new(-2.0, 2.0), C64::new(2.0, 6.0)));
    }

    #[test]
    fn pade_first_order_roots_in_closed_form() {
        // [1/1]: e^{-s tau} ~ (1 - s tau / 2) / (1 + s tau / 2). For s^2 + k + kd e^{-s tau}:
        // (s^2 + k)(1 + s tau / 2) + kd (1 - s tau / 2) = 0, a cubic; with tau = 2:
        // s^3 + s^2 + (k - kd) s + (k + kd) = 0; k = 2, kd = 0 gives s = -1, +-i sqrt(2).
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        let system = DelayedSecondOrder {
            mass: one(1.0),
            damping: one(0.0),
            stiffness: one(2.0),
            delayed_stiffness: one(0.0),
            tau: 2.0,
        };
        let roots = pade_roots(&system, 1).expect("roots");
        let want = [C64::new(0.0, 2f64.sqrt()), C64::new(0.0, -(2f64.sqrt())), C64::new(-1.0, 0.0)];
        for (got, want) in roots.iter().zip(want) {
            assert!((got - want).norm() < 1e-13, "{roots:?}");
        }
    }
}
