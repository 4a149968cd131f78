use std::path::Path;

use wire::timing_model::{Distribution, Misses, Stalls, TimingModel};

use super::*;

fn trace_text() -> String {
    "# pdp-timing-trace 1\n# rate_hz 1000\n# ticks 3\n# mode wall\ntick,late_ns,state,arrivals\n0,48211,on-time,0@70412\n1,51002,missed,\n2,60113,on-time,1@18870;2@73220\n".into()
}

#[test]
fn a_trace_reads_back_to_the_same_text_and_schedule() {
    let trace = TimingTrace::parse(Path::new("t.timing"), &trace_text()).expect("valid");
    assert_eq!(trace.to_text(), trace_text());
    assert_eq!((trace.ticks(), trace.state(1), trace.late_ns(2)), (3, TickState::Missed, 60113));
    assert_eq!(trace.state_counts(), [2, 1, 0]);
    let schedule = Schedule::recorded(trace);
    let tick2: Vec<Arrival> = schedule.arrivals(2).collect();
    assert_eq!(tick2, [Arrival { tick: 2, seq: 1, at_ns: 2_018_870 }, Arrival { tick: 2, seq: 2, at_ns: 2_073_220 }]);
    assert_eq!(schedule.arrivals(1).count(), 0);
    assert!(schedule.delivered(1) && schedule.mismatch(1000, 3).is_none());
    assert_eq!(schedule.mismatch(2000, 3).as_deref(), Some("recorded at 1000 Hz, but this run is at 2000 Hz"));
    assert_eq!(schedule.mismatch(1000, 4).as_deref(), Some("holds 3 ticks, but this run has 4"));
    let ideal = Schedule::Ideal { period_ns: 1_000_000 };
    assert_eq!(ideal.arrivals(7).collect::<Vec<_>>(), [Arrival { tick: 7, seq: 7, at_ns: 7_000_000 }]);
}

#[test]
fn truncated_corrupt_and_foreign_traces_are_refused_with_the_line() {
    let good = trace_text();
    let cut = &good[..good.len() - 10];
    for (text, want) in [
        (good.replace("2,60113,on-time,1@18870;2@73220\n", ""), "truncated: 2 of 3 ticks"),
        (good.replace("0,48211,on-time,0@70412\n", ""), "line 6: tick 1: expected tick 0"),
        (cut.to_owned(), "truncated: the last line is incomplete"),
        (good[..good.len() - 1].to_owned(), "truncated: the last line is incomplete"),
        (good.replace("1@18870", "3@18870"), "line 8: arrival \"3@18870\": command 3 arrives before its tick began"),
        (good.replace("0@70412", "0@-70412"), "command 0 arrives before its tick began"),
        (good.replace("1@18870;2@73220", "2@73220;1@18870"), "out of order"),
        (good.replace("missed", "late"), "line 7: state \"late\""),
        (good.replace("# pdp-timing-trace 1", "tick,q0"), "line 1: not a timing trace"),
        (good.replace("# rate_hz 1000", "# rate_hz 0"), "line 2: rate_hz 0"),
        (good + "3,0,on-time,3@1\n", "after the last of 3 ticks"),
    ] {
        let e = TimingTrace::parse(Path::new("t.timing"), &text).expect_err(want).to_string();
        assert!(e.contains(want) && e.starts_with("t.timing: "), "want {want:?} in {e}");
    }
}

fn model() -> TimingModel {
    TimingModel {
        note: String::new(),
        latency_us: Distribution::quantiles(vec![0.0, 0.5, 0.99, 1.0], vec![40.0, 70.0, 300.0, 900.0]),
        misses: Some(Misses { probability: 0.01, late_by_us: Distribution::constant(150.0) }),
        stalls: Some(Stalls { per_second: 0.5, length_ms: Distribution::constant(40.0), relay_depth: 16 }),
    }
}

/// A command more than a tick late makes the next one miss too (arrivals
/// are in order): the synthesis doubles the misses, and the fit, which
/// leaves out the misses a late predecessor forces, gives back the model's
/// probability of a miss of its own.
#[test]
fn misses_forced_by_a_late_predecessor_are_not_counted_twice() {
    let ticks = 200_000;
    let late = TimingModel {
        misses: Some(Misses { probability: 0.02, late_by_us: Distribution::constant(1500.0) }),
        stalls: None,
        ..model()
    };
    let trace = synthesize(&late, 1.0, Ingredients::ALL, 1000, ticks, 5);
    let missed = trace.state_counts()[1] as f64 / ticks as f64;
    assert!((missed - 0.04).abs() < 0.004, "every miss forces one more: {missed}");
    let misses = fit(&[&trace], String::new()).misses.expect("misses");
    let sd = (0.02 * 0.98 / ticks as f64).sqrt();
    assert!((misses.probability - 0.02).abs() < 4.0 * sd, "{}", misses.probability);
    assert!((misses.late_by_us.median() - 1500.0).abs() < 1.0, "{:?}", misses.late_by_us);
}

/// Scale 0 is the ideal schedule: every command at the start of its tick.
#[test]
fn synthesis_at_scale_zero_is_ideal() {
    let trace = synthesize(&model(), 0.0, Ingredients::ALL, 1000, 5000, 3);
    assert_eq!(trace.state_counts(), [5000, 0, 0]);
    assert!(
        trace
            .arrivals()
            .iter()
            .enumerate()
            .all(|(k, a)| *a == Arrival { tick: k as u64, seq: k as u64, at_ns: k as u64 * 1_000_000 })
    );
}

/// Synthesize from a model, fit the result: the model comes back (the miss
/// probability within its sampling error, the latency quantiles, the
/// stalls' rate, length and relay depth), and ingredients left out are gone.
#[test]
fn a_fitted_synthesis_gives_back_its_model() {
    let ticks = 200_000;
    let trace = synthesize(&model(), 1.0, Ingredients::ALL, 1000, ticks, 11);
    let text = trace.to_text();
    let back = TimingTrace::parse(Path::new("s.timing"), &text).expect("a synthesized trace reads back");
    let fitted = fit(&[&back], "test".into());
    let misses = fitted.misses.expect("misses");
    let sd = (0.01 * 0.99 / ticks as f64).sqrt();
    assert!((misses.probability - 0.01).abs() < 4.0 * sd, "{}", misses.probability);
    assert!((misses.late_by_us.median() - 150.0).abs() < 1.0, "{:?}", misses.late_by_us);
    // The thin tail moves most: a command queued behind a late one (after
    // a miss or a stall) arrives later than its own latency says.
    for (p, tolerance) in [(0.25, 0.02), (0.5, 0.02), (0.9, 0.02), (0.99, 0.1)] {
        let (got, want) = (fitted.latency_us.quantile(p), model().latency_us.quantile(p));
        assert!((got - want).abs() < tolerance * want + 1.0, "p = {p}: {got} vs {want}");
    }
    let stalls = fitted.stalls.expect("stalls");
    assert!((stalls.per_second - 0.5).abs() < 0.25, "{}", stalls.per_second);
    assert!((stalls.length_ms.median() - 40.0).abs() < 1.0 && stalls.relay_depth == 16, "{stalls:?}");
    let none = Ingredients { misses: false, stalls: false, ..Ingredients::ALL };
    let calm = fit(&[&synthesize(&model(), 1.0, none, 1000, ticks, 11)], String::new());
    assert!(calm.misses.is_none() && calm.stalls.is_none(), "{calm:?}");
    let no_jitter =
        fit(&[&synthesize(&model(), 2.0, Ingredients { jitter: false, ..none }, 1000, 1000, 1)], String::new());
    assert_eq!((no_jitter.latency_us.quantile(0.0), no_jitter.latency_us.quantile(1.0)), (140.0, 140.0));
}
