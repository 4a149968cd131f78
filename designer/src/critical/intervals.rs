//! Stable delay intervals from the critical delays: the number of unstable
//! roots is constant between consecutive crossings (it changes only when a
//! root passes the imaginary axis), so the spectrum engine counts it once per
//! piece.

use nalgebra::DMatrix;

use super::{CriticalError, Crossing, check_first_order, check_second_order, check_tau_max};
use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::{Dde, DelayEquation, SpectrumOptions, roots_right_of};

/// The intervals of `tau` in `(0, tau_max]` on which every characteristic
/// root of the system has `Re s < 0`.
///
/// The number of unstable roots is constant between consecutive critical
/// delays, so it is counted once, with the spectrum engine, at the midpoint
/// of each piece `(0, tau_1), (tau_1, tau_2), ..., (tau_k, tau_max)` (at
/// another interior point if the engine fails at the midpoint); adjacent
/// stable pieces are merged. `crossings` should come from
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
        all_stable(&at, tau, options)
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
        all_stable(&Dde { a0: a0.clone(), delayed: vec![(tau, a1.clone())] }, tau, options)
    })
}

/// Whether the engine finds no root with `Re s >= 0`.
fn all_stable(equation: &impl DelayEquation, tau: f64, options: &SpectrumOptions) -> Result<bool, CriticalError> {
    let spectrum = roots_right_of(equation, 0.0, options).map_err(|source| CriticalError::Spectrum { tau, source })?;
    if !spectrum.resolved {
        return Err(CriticalError::Unresolved { tau });
    }
    Ok(spectrum.roots.is_empty())
}

/// Where in a piece the count is tried: the midpoint first.
const RETRY_FRACTIONS: [f64; 5] = [0.5, 0.381966, 0.618034, 0.25, 0.75];

/// Splits `(0, tau_max]` at the crossings, tests each piece at its midpoint
/// (or, if the engine fails there, at another interior point) and merges
/// adjacent stable pieces.
fn stable_pieces(
    crossings: &[Crossing],
    tau_max: f64,
    mut stable_at: impl FnMut(f64) -> Result<bool, CriticalError>,
) -> Result<Vec<(f64, f64)>, CriticalError> {
    if let Some(bad) = crossings.iter().find(|c| !c.tau.is_finite()) {
        return Err(CriticalError::BadCrossing(bad.tau));
    }
    let mut breaks: Vec<f64> = crossings.iter().map(|c| c.tau).filter(|t| *t > 0.0 && *t < tau_max).collect();
    breaks.sort_by(f64::total_cmp);
    breaks.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    breaks.insert(0, 0.0);
    breaks.push(tau_max);
    let mut intervals: Vec<(f64, f64)> = Vec::new();
    for piece in breaks.windows(2) {
        let (a, b) = (piece[0], piece[1]);
        // The count is the same anywhere inside the piece: if the engine
        // fails at the midpoint (its QR iteration can miss convergence on a
        // particular matrix), another interior point answers as well.
        let mut verdict = Err(CriticalError::BadCrossing(f64::NAN));
        for fraction in RETRY_FRACTIONS {
            verdict = stable_at(a + fraction * (b - a));
            if !matches!(verdict, Err(CriticalError::Spectrum { .. } | CriticalError::Unresolved { .. })) {
                break;
            }
        }
        if !verdict? {
            continue;
        }
        match intervals.last_mut() {
            Some(last) if last.1 == a => last.1 = b,
            _ => intervals.push((a, b)),
        }
    }
    Ok(intervals)
}
