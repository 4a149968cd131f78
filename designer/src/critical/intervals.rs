//! Stable delay intervals from the critical delays: the number of unstable
//! roots is constant between consecutive crossings (it changes only when a
//! root passes the imaginary axis), and each crossing changes it by two (a
//! pair `+-i omega`) in the direction of `Re ds/dtau` (Cooke and van den
//! Driessche). The count is followed through the crossings, and the
//! spectrum engine confirms it wherever it says stable.

use nalgebra::DMatrix;

use super::{CriticalError, Crossing, Direction, check_first_order, check_second_order, check_tau_max};
use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::{Dde, DelayEquation, SpectrumOptions, roots_right_of};

/// The intervals of `tau` in `(0, tau_max]` on which every characteristic
/// root of the system has `Re s < 0`.
///
/// The number of unstable roots is constant between consecutive critical
/// delays. It is counted with the spectrum engine on the first piece
/// `(0, tau_1)`, then carried through each crossing (`+2` for a
/// destabilizing pair, `-2` for a stabilizing one); a piece where it comes
/// to zero is a stable candidate, and the engine counts it there (at the
/// midpoint, or at another interior point if the engine fails at the
/// midpoint), which also restarts the count if the crossings missed
/// something. Pieces the count keeps unstable need no spectrum: on plants
/// with many crossings (many modes, several inputs) that is most of them.
/// Adjacent stable pieces are merged. `crossings` should come from
/// [`critical_delays`](super::critical_delays) on the same system with at
/// least the same `tau_max`.
pub fn stable_intervals(
    system: &DelayedSecondOrder,
    crossings: &[Crossing],
    tau_max: f64,
    options: &SpectrumOptions,
) -> Result<Vec<(f64, f64)>, CriticalError> {
    check_tau_max(tau_max)?;
    check_second_order(system)?;
    let mut at = system.clone();
    stable_pieces(crossings, tau_max, |tau| {
        at.tau = tau;
        unstable_count(&at, tau, options)
    })
}

/// [`stable_intervals`] for `x' = A0 x + A1 x(t - tau)`.
pub fn stable_intervals_first_order(
    a0: &DMatrix<f64>,
    a1: &DMatrix<f64>,
    crossings: &[Crossing],
    tau_max: f64,
    options: &SpectrumOptions,
) -> Result<Vec<(f64, f64)>, CriticalError> {
    check_tau_max(tau_max)?;
    check_first_order(a0, a1)?;
    stable_pieces(crossings, tau_max, |tau| {
        unstable_count(&Dde { a0: a0.clone(), delayed: vec![(tau, a1.clone())] }, tau, options)
    })
}

/// How many roots (with multiplicity) the engine finds with `Re s >= 0`.
fn unstable_count(equation: &impl DelayEquation, tau: f64, options: &SpectrumOptions) -> Result<usize, CriticalError> {
    let spectrum = roots_right_of(equation, 0.0, options).map_err(|source| CriticalError::Spectrum { tau, source })?;
    if !spectrum.resolved {
        return Err(CriticalError::Unresolved { tau });
    }
    Ok(spectrum.unstable_count())
}

/// Where in a piece the count is tried: the midpoint first.
const RETRY_FRACTIONS: [f64; 5] = [0.5, 0.381966, 0.618034, 0.25, 0.75];

/// Splits `(0, tau_max]` at the crossings, follows the unstable count
/// through them, counts with `unstable_at` on the first piece and wherever
/// the count comes to zero, and merges adjacent stable pieces.
fn stable_pieces(
    crossings: &[Crossing],
    tau_max: f64,
    mut unstable_at: impl FnMut(f64) -> Result<usize, CriticalError>,
) -> Result<Vec<(f64, f64)>, CriticalError> {
    if let Some(bad) = crossings.iter().find(|c| !c.tau.is_finite()) {
        return Err(CriticalError::BadCrossing(bad.tau));
    }
    let mut breaks: Vec<f64> = crossings.iter().map(|c| c.tau).filter(|t| *t > 0.0 && *t < tau_max).collect();
    breaks.sort_by(f64::total_cmp);
    breaks.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    breaks.insert(0, 0.0);
    breaks.push(tau_max);
    // The count is the same anywhere inside the piece: if the engine fails
    // at the midpoint (its QR iteration can miss convergence on a
    // particular matrix), another interior point answers as well.
    let mut count_in = |a: f64, b: f64| {
        let mut verdict = Err(CriticalError::BadCrossing(f64::NAN));
        for fraction in RETRY_FRACTIONS {
            verdict = unstable_at(a + fraction * (b - a));
            if !matches!(verdict, Err(CriticalError::Spectrum { .. } | CriticalError::Unresolved { .. })) {
                break;
            }
        }
        verdict
    };
    let mut intervals: Vec<(f64, f64)> = Vec::new();
    let mut count: i64 = 0;
    for (k, piece) in breaks.windows(2).enumerate() {
        let (a, b) = (piece[0], piece[1]);
        if k > 0 {
            // Every crossing at the break between this piece and the last.
            let change: i64 = crossings
                .iter()
                .filter(|c| (c.tau - a).abs() <= 1e-12 * a.abs())
                .map(|c| if c.direction == Direction::Destabilizing { 2 } else { -2 })
                .sum();
            count += change;
        }
        if k == 0 || count <= 0 {
            count = i64::try_from(count_in(a, b)?).unwrap_or(i64::MAX);
        }
        if count != 0 {
            continue;
        }
        match intervals.last_mut() {
            Some(last) if last.1 == a => last.1 = b,
            _ => intervals.push((a, b)),
        }
    }
    Ok(intervals)
}
