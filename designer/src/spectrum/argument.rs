//! The number of characteristic roots right of a line, by the argument
//! principle on `det Delta(s)` (n x n): a cheap certificate that a set of
//! roots found otherwise (by continuation, say) is complete.
//!
//! The region is `D = {Re s > r} ∩ {|s| < R}`, with R beyond
//! [`CharacteristicMatrix::root_radius`]: no root right of the line lies
//! outside it, none on its arc. For a real equation `det Delta(conj s) =
//! conj det Delta(s)`, so the change of `arg det Delta` around the boundary
//! of D is twice its change along the upper half, from `(R, 0)` along the
//! arc to `(r, h)` and down the chord to `(r, 0)`; the count is that change
//! over pi. The argument is followed with steps whose halves each turn it
//! by less than [`TURN`]: an increment taken across a step then cannot be off
//! by a multiple of `2 pi` unless a root lies closer to the path than the
//! step is long, and steps shrink near roots.

use super::characteristic::CharacteristicMatrix;
use super::dde::C64;

/// The number of roots (with multiplicity) with `Re s > r`, or `None` when
/// a root lies on (or within rounding of) the line, or the argument could
/// not be followed.
pub fn count_right_of(delta: &CharacteristicMatrix, r: f64) -> Option<usize> {
    let radius = 1.05 * delta.root_radius(r) + 1e-3 * (1.0 + r.abs());
    if !(radius.is_finite() && radius > r) {
        return None;
    }
    // The arc from angle 0 to phi (where it meets the line), then the chord.
    let h = (radius * radius - r * r).max(0.0).sqrt();
    let phi = h.atan2(r);
    let arc = |t: f64| C64::from_polar(radius, phi * t);
    let chord = |t: f64| C64::new(r, h * (1.0 - t));
    let turn = winding(delta, &arc)? + winding(delta, &chord)?;
    let count = turn / std::f64::consts::PI;
    let nearest = count.round();
    ((count - nearest).abs() < 0.1 && nearest >= 0.0).then_some(nearest as usize)
}

/// The change of `arg det Delta(path(t))` for `t` from 0 to 1.
fn winding(delta: &CharacteristicMatrix, path: &dyn Fn(f64) -> C64) -> Option<f64> {
    let det = |t: f64| delta.determinant_phase(path(t));
    let (mut t, mut f) = (0.0, det(0.0)?);
    let mut step: f64 = 1.0 / 64.0;
    let mut total = 0.0;
    while t < 1.0 {
        let h = step.min(1.0 - t);
        if h < 1e-13 {
            return None;
        }
        let (fm, f1) = (det(t + 0.5 * h)?, det(t + h)?);
        let (a, b) = ((fm / f).arg(), (f1 / fm).arg());
        if a.abs() > TURN || b.abs() > TURN {
            step = 0.5 * h;
            continue;
        }
        total += a + b;
        (t, f) = (t + h, f1);
        step = 1.5 * h;
    }
    Some(total)
}

/// Largest turn of the argument over half a step, rad.
const TURN: f64 = 0.7;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::Dde;

    #[test]
    fn counts_the_roots_of_a_scalar_dde_right_of_lines() {
        // x' = -x(t - 1): roots -0.3181 +- 1.3372i (W0), -2.0623 +- 7.5886i (W1), ...
        let dde = Dde {
            a0: nalgebra::DMatrix::zeros(1, 1),
            delayed: vec![(1.0, nalgebra::DMatrix::from_element(1, 1, -1.0))],
        };
        let delta = CharacteristicMatrix::first_order(&dde);
        assert_eq!(count_right_of(&delta, 0.0), Some(0));
        assert_eq!(count_right_of(&delta, -0.5), Some(2));
        assert_eq!(count_right_of(&delta, -2.1), Some(4));
    }
}
