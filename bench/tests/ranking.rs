//! The ranking of a study's controllers from synthetic run summaries: the
//! paired factor over the leader, separability, lost runs, and the level
//! where the leader changes.

use bench::analysis::{Predictions, RunResult, UnitPrediction, analyse, ranking_changes};
use bench::study::{Contender, Experiment, Study, Timing, Velocity};
use bench::summary::RunSummary;
use plant_proc::stats::RunStats;

fn study(levels: &[f64], seeds: u64) -> Study {
    let c = |id: &str| Contender {
        id: id.into(),
        label: id.into(),
        file: "x.toml".into(),
        velocity: Velocity::None,
        velocity_power_ratio: 1.0,
    };
    Study {
        plant: "p.toml".into(),
        rate_hz: 1000.0,
        duration_s: 10.0,
        window_start_s: 2.0,
        initial: vec![0.0],
        seeds: (1..=seeds).collect(),
        contenders: vec![c("a"), c("b"), c("c")],
        experiments: vec![Experiment { timing: Timing::Ideal, levels: levels.to_vec() }],
        timing_model: None,
    }
}

/// A run of contender `k` at `level` and `seed` with angle RMS `rms`: one
/// tick at `q = rms` through plant-proc's own statistics (so the peak is
/// `rms` too, and a run at 1 rad or more has a fallen pendulum).
fn result(s: &Study, k: usize, level: f64, seed: u64, rms: f64) -> RunResult {
    let planned = s
        .runs(std::path::Path::new("x"))
        .into_iter()
        .find(|r| r.contender == k && r.level == level && r.seed == seed)
        .expect("a planned run");
    let mut stats = RunStats::new(1, 1, 0);
    stats.tick(0, &[rms], &[rms]);
    let summary = RunSummary {
        label: None,
        plant: "p.toml".into(),
        mode: "lockstep".into(),
        rate_hz: 1000,
        ticks_planned: 1,
        initial: vec![0.0],
        completed: true,
        error: None,
        outcome: stats.outcome(&["theta".into()], &[rms], [0.0, 0.001]),
        timing: stats.timing(Default::default(), 1.0),
    };
    RunResult { planned, summary }
}

/// The same prediction for every contender, at unit power: 1; for the
/// timing, none.
fn unit() -> Predictions {
    let one = UnitPrediction { position_rms: vec![1.0], input_rms: vec![1.0] };
    vec![vec![(Some(one), None); 3]]
}

#[test]
fn paired_seeds_separate_what_their_spread_alone_would_not() {
    let s = study(&[1e-9], 4);
    // The seeds' noise makes every controller's RMS swing by a factor 2,
    // but b is always 1.5 times a: only pairing shows it. c equals a, give
    // or take 1%.
    let scale = [1.0, 2.0, 1.3, 0.7];
    let mut runs = Vec::new();
    for (i, f) in scale.iter().enumerate() {
        let seed = i as u64 + 1;
        runs.push(result(&s, 0, 1e-9, seed, 1e-3 * f));
        runs.push(result(&s, 1, 1e-9, seed, 1.5e-3 * f));
        runs.push(result(&s, 2, 1e-9, seed, 1e-3 * f * if seed.is_multiple_of(2) { 1.01 } else { 0.99 }));
    }
    let a = analyse(&s, &runs, &unit());
    let r = &a.rankings[0];
    assert_eq!(r.order[2], 1, "b is last");
    let b_factor = r.log_ratio_to_leader[2].unwrap();
    assert!((b_factor.mean.exp() - 1.5).abs() < 0.02 && b_factor.half_width < 0.05, "{b_factor:?}");
    assert_eq!(r.tied_with_best, vec![r.order[1]], "a and c are not separable; b is");
    let cell_b = a.cells.iter().find(|c| c.contender == 1).unwrap();
    assert!(cell_b.combined_rms.unwrap().half_width > 0.5 * 1.5e-3, "unpaired, b's interval is wide");
}

#[test]
fn a_controller_that_loses_runs_ranks_last_and_the_change_is_reported() {
    let s = study(&[1e-9, 1e-6], 3);
    let mut runs = Vec::new();
    for seed in 1..=3 {
        // At 1e-9, a is best; at 1e-6, a falls over (1 rad) once.
        runs.push(result(&s, 0, 1e-9, seed, 1e-4));
        runs.push(result(&s, 1, 1e-9, seed, 3e-4 * (1.0 + 0.01 * seed as f64)));
        runs.push(result(&s, 2, 1e-9, seed, 5e-4));
        runs.push(result(&s, 0, 1e-6, seed, if seed == 2 { 1.0 } else { 1e-2 }));
        runs.push(result(&s, 1, 1e-6, seed, 3e-2));
        runs.push(result(&s, 2, 1e-6, seed, 5e-2));
    }
    let a = analyse(&s, &runs, &unit());
    assert_eq!(a.rankings[0].order, vec![0, 1, 2]);
    assert_eq!(a.rankings[1].order, vec![1, 2, 0]);
    let lost = a.cells.iter().find(|c| c.contender == 0 && c.level == 1e-6).unwrap();
    assert_eq!((lost.runs, lost.lost), (3, 1));
    assert_eq!(ranking_changes(&a.rankings), vec![(0, 1e-6, 0, 1)]);
    // The prediction scales as sqrt(P).
    let cell = a.cells.iter().find(|c| c.contender == 1 && c.level == 1e-6).unwrap();
    assert!((cell.ideal.0[0] - 1e-3).abs() < 1e-15 && cell.predicted.is_none());
}
