//! Refinements between the grid points of a sweep: the delay that
//! minimizes the spectral abscissa (the paper's choice tau = 0.14 s in
//! §4.2, Fig. 6), and the delays where it crosses zero.

use super::track::{DUPLICATE, MERGING, Track, Tracker, abscissa};
use super::{SweepError, SweepOptions, SweepPoint};
use crate::closed_loop::DelayedSecondOrder;

/// Grid size of the sweep that [`best_tau`] refines.
pub const BEST_TAU_GRID: usize = 101;

/// The delay in `[lo, hi]` that minimizes `alpha(tau)`, and `alpha` there:
/// the best points of a [`BEST_TAU_GRID`]-point sweep, each local minimum
/// of the grid refined by golden-section search (robust where `alpha` is
/// not smooth: where two root branches cross it has a kink, and where a
/// complex pair meets the real axis, as at the optimum of the paper's DIP
/// design, a square-root cusp). `lo` and `hi` are included.
///
/// Inside the search the rightmost roots are followed by Newton's method
/// from the nearest grid point's certified roots; where that looks
/// unreliable (a failure, or a root that turns from complex to real or
/// back), the argument principle certifies the evaluation and the
/// collocation engine replaces it if they disagree. The final delay is
/// certified once more, and the search repeated on exact spectra if that
/// certificate fails.
pub fn best_tau(
    system: &DelayedSecondOrder,
    lo: f64,
    hi: f64,
    options: &SweepOptions,
) -> Result<(f64, f64), SweepError> {
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        return Err(SweepError::BadInterval { lo, hi });
    }
    let n = BEST_TAU_GRID;
    let taus: Vec<f64> = (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect();
    let (sweep, history) = Tracker::sweep(system, &taus, options)?;
    let mut tracker = Tracker::new(system, options)?;
    let points = sweep.points;
    let minima: Vec<usize> = (0..n)
        .filter(|&i| {
            let (left, right) = (points[i.saturating_sub(1)], points[(i + 1).min(n - 1)]);
            points[i].abscissa <= left.abscissa && points[i].abscissa <= right.abscissa
        })
        .collect();
    let grid_best =
        points.iter().fold((f64::NAN, f64::INFINITY), |b, p| if p.abscissa < b.1 { (p.tau, p.abscissa) } else { b });
    let search = |tracker: &mut Tracker, exact: bool| -> Result<(f64, f64), SweepError> {
        let mut best = grid_best;
        for &i in &minima {
            let (a, b) = (taus[i.saturating_sub(1)], taus[(i + 1).min(n - 1)]);
            let refined = golden(
                |t| {
                    // The grid point nearest t, of the three around the minimum.
                    let g = [i.saturating_sub(1), i, (i + 1).min(n - 1)]
                        .into_iter()
                        .min_by(|&x, &y| (taus[x] - t).abs().total_cmp(&(taus[y] - t).abs()))
                        .unwrap_or(i);
                    followed(tracker, &history[g], taus[g], t, exact)
                },
                a,
                b,
            )?;
            if refined.1 < best.1 {
                best = refined;
            }
        }
        Ok(best)
    };
    let best = search(&mut tracker, false)?;
    // Certify the result once: the exact abscissa at the chosen delay.
    let exact = abscissa(&tracker.global(best.0)?);
    if (exact - best.1).abs() <= 1e-10 * (1.0 + exact.abs()) {
        return Ok(best);
    }
    search(&mut tracker, true)
}

/// `alpha(t)` from the roots certified at the grid delay `tau`, followed to
/// `t` by Newton (or, with `exact`, from the collocation engine).
fn followed(tracker: &mut Tracker, roots: &[Track], tau: f64, t: f64, exact: bool) -> Result<f64, SweepError> {
    if exact || t == tau {
        return if exact { Ok(abscissa(&tracker.global(t)?)) } else { Ok(abscissa(roots)) };
    }
    let continued = tracker.advance(roots, tau, t, DUPLICATE);
    // Roots that turned from complex to real (or back), or crowd together,
    // may have left one behind: the count decides.
    let changed = |c: &[Track]| c.iter().zip(roots).any(|(a, b)| a.is_real() != b.is_real());
    let crowded = |c: &[Track]| {
        c.iter().enumerate().any(|(i, a)| {
            let near = |b: &Track| (a.s - b.s).norm().min((a.s.conj() - b.s).norm()) < MERGING * (1.0 + a.s.norm());
            (!a.is_real() && 2.0 * a.s.im < MERGING * (1.0 + a.s.norm())) || c[i + 1..].iter().any(near)
        })
    };
    match continued {
        Some(c) if !changed(&c) && !crowded(&c) => Ok(abscissa(&c)),
        Some(c) if tracker.certifies(&c, t) => Ok(abscissa(&c)),
        _ => Ok(abscissa(&tracker.global(t)?)),
    }
}

/// The delays in `(taus[1], taus[last]]` where `alpha` changes sign between
/// two grid points, each refined by the Illinois variant of regula falsi
/// on `alpha(t)` followed from the left grid point's certified roots (to
/// `1e-13 (1 + t)`): where a pair of roots crosses the imaginary axis,
/// which the critical delays of Eqs. (37)-(42) give independently. The
/// first point is skipped (at `tau = 0` an undamped loop has every root on
/// the axis).
pub(super) fn zero_crossings(
    tracker: &mut Tracker,
    taus: &[f64],
    points: &[SweepPoint],
    history: &[Vec<Track>],
) -> Result<Vec<f64>, SweepError> {
    let mut out = Vec::new();
    for i in 1..points.len().saturating_sub(1) {
        let (fa, fb) = (points[i].abscissa, points[i + 1].abscissa);
        if (fa < 0.0) == (fb < 0.0) {
            continue;
        }
        let f = |tracker: &mut Tracker, t: f64| followed(tracker, &history[i], taus[i], t, false);
        let (mut a, mut b, mut fa, mut fb) = (taus[i], taus[i + 1], fa, fb);
        let mut side = 0;
        for _ in 0..100 {
            if (b - a).abs() <= 1e-13 * (1.0 + b.abs()) || fa == 0.0 {
                break;
            }
            let c = (a * fb - b * fa) / (fb - fa);
            let fc = f(tracker, c)?;
            if (fc < 0.0) == (fb < 0.0) {
                (b, fb) = (c, fc);
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                (a, fa) = (c, fc);
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
        }
        out.push(if fa.abs() <= fb.abs() { a } else { b });
    }
    Ok(out)
}

/// Golden-section search for the minimum of `f` on `[a, b]`, to a bracket
/// of `1e-11 (1 + |t|)`; returns the best point evaluated.
fn golden(mut f: impl FnMut(f64) -> Result<f64, SweepError>, mut a: f64, mut b: f64) -> Result<(f64, f64), SweepError> {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    while b - a > 1e-11 * (1.0 + b.abs()) {
        if fc <= fd {
            (b, d, fd) = (d, c, fc);
            c = b - r * (b - a);
            fc = f(c)?;
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + r * (b - a);
            fd = f(d)?;
        }
    }
    Ok(if fc <= fd { (c, fc) } else { (d, fd) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_golden_section_finds_a_cusp_minimum() {
        let (t, f) = golden(|t| Ok((t - 0.3).abs().sqrt()), 0.0, 1.0).expect("golden");
        assert!((t - 0.3).abs() < 1e-10 && f < 1e-5, "{t} {f}");
    }
}
