//! Refinement of approximate characteristic roots on the exact
//! characteristic matrix: Newton's method on `det Delta(s)` and a residual
//! filter.

use super::dde::{C64, Dde};

/// `d/ds log det Delta(s) = tr(Delta(s)^-1 Delta'(s))`, or `None` where
/// `Delta(s)` is numerically singular.
pub(crate) fn log_derivative(dde: &Dde, s: C64) -> Option<C64> {
    let (delta, slope) = dde.characteristic(s);
    let x = delta.lu().solve(&slope)?;
    let t = x.trace();
    (t.re.is_finite() && t.im.is_finite()).then_some(t)
}

/// Newton's method on `det Delta(s) = 0` from `s0`: `s <- s - 1 / tr(Delta^-1 Delta')`.
///
/// Converges quadratically to simple roots, and linearly to multiple ones
/// down to a floor of about `eps^(1/m)`. Returns the last iterate and whether
/// the step fell below `1e-13 (1 + |s|)`; an unconverged iterate is still a
/// good place to look for a multiple root (see [`super::contour`]).
pub(crate) fn newton(dde: &Dde, s0: C64) -> (C64, bool) {
    let mut s = s0;
    for _ in 0..60 {
        let Some(t) = log_derivative(dde, s) else { return (s, true) };
        let mut step = t.inv();
        // A step far larger than the distance scale means the iterate left
        // the basin: damp it so Newton cannot jump to an unrelated root.
        let limit = 0.5 * (1.0 + s.norm());
        if step.norm() > limit {
            step *= limit / step.norm();
        }
        s -= step;
        if step.norm() <= 1e-13 * (1.0 + s.norm()) {
            return (s, true);
        }
    }
    (s, false)
}

/// Relative residual: `sigma_min(Delta(s))` over the size of the terms of
/// `Delta(s)`, `|s| + |A0| + sum_k |A_k| |e^{-s tau_k}|` (spectral norms).
pub(crate) fn residual(dde: &Dde, s: C64) -> f64 {
    let (delta, _) = dde.characteristic(s);
    let norm = |m: &nalgebra::DMatrix<f64>| m.clone().svd(false, false).singular_values.max();
    let terms = dde.delayed.iter().fold(s.norm() + norm(&dde.a0), |acc, (tau, a)| acc + norm(a) * (-s.re * tau).exp());
    delta.svd(false, false).singular_values.min() / terms.max(f64::MIN_POSITIVE)
}
