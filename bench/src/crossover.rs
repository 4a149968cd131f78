//! Where PDP overtakes each position-only competitor as the miss
//! probability grows: in the runs (the first sign change of the paired log
//! ratio of θ1, interpolated in log p) and in the jump-linear prediction
//! (the same on the predicted RMS).

use crate::report::Inputs;
use crate::study::Timing;

/// PDP against one competitor.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// The PDP contender.
    pub pdp: usize,
    /// The competitor (an LQR that sees positions only).
    pub rival: usize,
    /// The probability where the prediction has PDP overtake it.
    pub predicted: Option<f64>,
    /// The probability where the runs have PDP overtake it.
    pub measured: Option<f64>,
    /// Whether, at the first probability on or past `measured`, the two
    /// θ1 intervals (95%) overlap: the runs do not separate them there.
    pub tied: bool,
}

/// The first `p` where `d` (PDP's log RMS less the rival's) turns from
/// positive to negative, interpolated linearly in `log p`; the smallest
/// `p` if it is negative from the start.
pub fn first_crossing(points: &[(f64, f64)]) -> Option<f64> {
    let first = points.first()?;
    if first.1 < 0.0 {
        return Some(first.0);
    }
    points.windows(2).find(|w| w[0].1 >= 0.0 && w[1].1 < 0.0).map(|w| {
        let (a, b) = (w[0].0.ln(), w[1].0.ln());
        (a + (b - a) * w[0].1 / (w[0].1 - w[1].1)).exp()
    })
}

/// Every (PDP, competitor) pair of the study's misses experiments.
pub fn crossings(inputs: &Inputs) -> Vec<Crossing> {
    let s = inputs.study;
    let mut misses: Vec<(usize, f64)> = s
        .experiments
        .iter()
        .enumerate()
        .filter_map(|(i, e)| if let Timing::Misses { probability } = e.timing { Some((i, probability)) } else { None })
        .collect();
    misses.sort_by(|a, b| a.1.total_cmp(&b.1));
    let Some(level) = misses.first().map(|&(i, _)| s.experiments[i].levels[0]) else { return Vec::new() };
    let theta = |i: usize, k: usize, predicted: bool| -> Option<f64> {
        let c = inputs.analysis.cell(i, level, k)?;
        if predicted { c.predicted.as_ref()?.0.first().copied() } else { Some(c.position_rms.first()?.mean) }
    };
    let interval = |i: usize, k: usize| {
        let e = inputs.analysis.cell(i, level, k)?.position_rms.first()?;
        Some((e.mean - e.half_width, e.mean + e.half_width))
    };
    let mut out = Vec::new();
    for pdp in (0..s.contenders.len()).filter(|&k| s.contenders[k].is_pdp()) {
        for rival in
            (0..s.contenders.len()).filter(|&k| !s.contenders[k].is_pdp() && s.contenders[k].velocity.position_only())
        {
            let curve = |predicted: bool| -> Vec<(f64, f64)> {
                misses
                    .iter()
                    .filter_map(|&(i, p)| {
                        let rival_rms = theta(i, rival, predicted).unwrap_or(f64::INFINITY);
                        Some((p, (theta(i, pdp, predicted)? / rival_rms).ln()))
                    })
                    .collect()
            };
            let measured = first_crossing(&curve(false));
            let tied =
                measured.and_then(|at| misses.iter().find(|&&(_, p)| p >= at * (1.0 - 1e-9))).is_some_and(|&(i, _)| {
                    match (interval(i, pdp), interval(i, rival)) {
                        (Some(a), Some(b)) => a.0 <= b.1 && b.0 <= a.1,
                        _ => false,
                    }
                });
            out.push(Crossing { pdp, rival, predicted: first_crossing(&curve(true)), measured, tied });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::first_crossing;

    #[test]
    fn crossings_interpolate_in_log_p() {
        assert_eq!(first_crossing(&[(1e-4, 0.5), (1e-3, 0.2)]), None);
        assert_eq!(first_crossing(&[(1e-4, -0.1), (1e-3, -0.2)]), Some(1e-4));
        let p = first_crossing(&[(1e-5, 1.0), (1e-4, 0.5), (1e-2, -0.5)]).expect("crosses");
        assert!((p / 1e-3 - 1.0).abs() < 1e-12, "{p}");
    }
}
