//! The stability chart of one mode on the `(kp, kdp)` plane (§3.1, Fig. 1).
//!
//! Every grid point gets the exact number of characteristic roots of
//! `m s^2 + c s + (k - kp) - kdp e^{-s tau} = 0` in the closed right half
//! plane, from the spectrum engine (not from Lemma 1, so the chart checks
//! the lemma). The boundaries are the crossing lines of Eq. (10),
//! `kdp = (-1)^j [(k - kp) - m j^2 pi^2 / tau^2]`, where a root crosses at
//! `s = i j pi / tau`; with damping they become the curves
//! `kdp = -c w / sin(w tau)`, `kp = k - m w^2 - kdp cos(w tau)`.

use serde::Serialize;

use crate::mode::ModalEquation;
use crate::spectrum::{SpectrumError, SpectrumOptions};

/// A stability chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityChart {
    /// The mode's mass m.
    pub mass: f64,
    /// The mode's damping c.
    pub damping: f64,
    /// The mode's stiffness k.
    pub stiffness: f64,
    /// The delay tau, s.
    pub tau: f64,
    /// Grid values of kp (the chart's x axis).
    pub kp: Vec<f64>,
    /// Grid values of kdp (the y axis).
    pub kdp: Vec<f64>,
    /// `counts[i][j]`: unstable roots (real part >= 0) at `(kp[i], kdp[j])`.
    pub counts: Vec<Vec<usize>>,
    /// The crossing lines (Eq. 10), clipped to the chart.
    pub lines: Vec<CrossingLine>,
    /// Grid points where the collocation size limit was reached before two
    /// sizes agreed (their counts may be wrong).
    pub unresolved: usize,
}

/// One boundary of the chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossingLine {
    /// Crossing frequency w, rad/s (`j pi / tau` without damping).
    pub omega: f64,
    /// Points `(kp, kdp)` along it.
    pub points: Vec<(f64, f64)>,
}

/// The default window: the first three stability triangles.
pub fn default_ranges(mass: f64, stiffness: f64, tau: f64) -> ((f64, f64), (f64, f64)) {
    let unit = mass * (std::f64::consts::PI / tau).powi(2);
    ((stiffness - 9.5 * unit, stiffness + 0.5 * unit), (-4.0 * unit, 4.0 * unit))
}

/// Computes the chart on a `resolution x resolution` grid; `progress(done,
/// total)` is called after every row.
pub fn stability_chart(
    mode: &ModalEquation,
    kp_range: (f64, f64),
    kdp_range: (f64, f64),
    resolution: usize,
    options: &SpectrumOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<StabilityChart, SpectrumError> {
    let grid = |(lo, hi): (f64, f64)| -> Vec<f64> {
        (0..resolution).map(|i| lo + (hi - lo) * (i as f64 + 0.5) / resolution as f64).collect()
    };
    let (kp, kdp) = (grid(kp_range), grid(kdp_range));
    let mut counts = Vec::with_capacity(resolution);
    let mut unresolved = 0;
    for (i, &p) in kp.iter().enumerate() {
        let row = kdp
            .iter()
            .map(|&d| {
                let s = ModalEquation { kp: p, kdp: d, ..*mode }.unstable_roots(options)?;
                unresolved += usize::from(!s.resolved);
                Ok(s.unstable_count())
            })
            .collect::<Result<Vec<_>, SpectrumError>>()?;
        counts.push(row);
        progress(i + 1, resolution);
    }
    let lines = crossing_lines(mode, kp_range, kdp_range);
    Ok(StabilityChart {
        mass: mode.mass,
        damping: mode.damping,
        stiffness: mode.stiffness,
        tau: mode.tau,
        kp,
        kdp,
        counts,
        lines,
        unresolved,
    })
}

fn crossing_lines(mode: &ModalEquation, kp_range: (f64, f64), kdp_range: (f64, f64)) -> Vec<CrossingLine> {
    let (m, c, k, tau) = (mode.mass, mode.damping, mode.stiffness, mode.tau);
    let pi = std::f64::consts::PI;
    // j = 0: a real root at s = 0, kdp = k - kp, for every damping.
    let mut lines =
        vec![CrossingLine { omega: 0.0, points: vec![(kp_range.0, k - kp_range.0), (kp_range.1, k - kp_range.1)] }];
    let in_window = |(p, d): (f64, f64)| {
        let (wp, wd) = (kp_range.1 - kp_range.0, kdp_range.1 - kdp_range.0);
        p >= kp_range.0 - wp && p <= kp_range.1 + wp && d >= kdp_range.0 - wd && d <= kdp_range.1 + wd
    };
    for j in 1..64 {
        let omega = j as f64 * pi / tau;
        if c == 0.0 {
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            let line = |p: f64| (p, sign * ((k - p) - m * omega * omega));
            let points = vec![line(kp_range.0), line(kp_range.1)];
            if points.iter().any(|&(_, d)| d >= kdp_range.0 && d <= kdp_range.1) {
                lines.push(CrossingLine { omega, points });
            }
        } else {
            // The branch with w tau in ((j-1) pi, j pi), sampled.
            let points: Vec<(f64, f64)> = (1..400)
                .map(|i| ((j - 1) as f64 + i as f64 / 400.0) * pi / tau)
                .map(|w| {
                    let d = -c * w / (w * tau).sin();
                    (k - m * w * w - d * (w * tau).cos(), d)
                })
                .filter(|&p| in_window(p))
                .collect();
            if points.len() > 1 {
                lines.push(CrossingLine { omega, points });
            }
        }
    }
    lines
}
