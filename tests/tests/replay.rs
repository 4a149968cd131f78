//! Timing as data: a wall run's timing trace, replayed in lockstep with the
//! same seed, gives that run again bit for bit (every tick's state and
//! input, the whole outcome), and so does the in-process reference loop
//! under the same schedule; a synthesized trace does the same between the
//! stack and the reference loop.

use std::path::Path;

use controller_proc::Velocity;
use plant_proc::timing::{Ingredients, Schedule, TimingTrace, synthesize};
use stack_tests::reference::{Scenario, run_scheduled};
use stack_tests::stack::run_stack;
use wire::timing_model::{Distribution, Misses, TimingModel};

/// The differenced LQR: of the contenders the one timing moves most.
fn scenario() -> Scenario {
    Scenario {
        controller: "controllers/dip-cart-lqr.toml",
        noise_power: 1e-8,
        velocity: Velocity::Difference,
        ..Scenario::pendulum_pdp(3.0)
    }
}

/// A lockstep run of `s` replaying the trace at `timing`.
fn replay(s: &Scenario, timing: &Path) -> stack_tests::stack::Finished {
    let replayed = run_stack(s, "replay", &[&format!("run.replay={}", timing.display())]);
    assert!(replayed.output.status.success(), "{}", replayed.stderr());
    replayed
}

#[test]
fn a_replayed_wall_run_is_that_run_again() {
    let s = scenario();
    let dir = std::env::temp_dir().join(format!("replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    let timing = dir.join("wall.timing");
    let wall = run_stack(&s, "wall", &[&format!("output.timing_trace={}", timing.display())]);
    assert!(wall.output.status.success(), "{}", wall.stderr());
    let recorded = TimingTrace::load(&timing).expect("a timing trace");
    let [on_time, missed, safe] = recorded.state_counts();
    println!("wall run: {on_time} ticks on time, {missed} missed, {safe} safe");
    let replayed = replay(&s, &timing);
    assert!(
        replayed.stderr().contains("replay: all 3000 ticks in the state the trace recorded"),
        "{}",
        replayed.stderr()
    );
    assert_eq!(replayed.outcome(), wall.outcome(), "the replay's outcome is the wall run's");
    assert!(replayed.trace == wall.trace, "every tick's state and input as on the wall clock");
    let (trace, outcome, _) = run_scheduled(&s, &Schedule::recorded(recorded));
    assert_eq!(wall.outcome(), &serde_json::to_value(&outcome).expect("JSON"));
    assert!(wall.trace.as_deref() == Some(trace.as_str()), "the reference loop under the same schedule");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_synthesized_timing_runs_the_same_through_the_stack_and_the_reference_loop() {
    let s = scenario();
    let model = TimingModel {
        note: String::new(),
        latency_us: Distribution::quantiles(vec![0.0, 0.5, 1.0], vec![30.0, 70.0, 400.0]),
        misses: Some(Misses { probability: 0.01, late_by_us: Distribution::constant(150.0) }),
        stalls: Some(wire::timing_model::Stalls {
            per_second: 2.0,
            length_ms: Distribution::constant(30.0),
            relay_depth: 16,
        }),
    };
    let trace = synthesize(&model, 1.0, Ingredients::ALL, 1000, 3000, 5);
    let dir = std::env::temp_dir().join(format!("replay-synth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    let path = dir.join("synth.timing");
    std::fs::write(&path, trace.to_text()).expect("write");
    let replayed = replay(&s, &path);
    let (reference, outcome, _) = run_scheduled(&s, &Schedule::recorded(trace));
    assert_eq!(replayed.outcome(), &serde_json::to_value(&outcome).expect("JSON"));
    assert!(
        replayed.trace.as_deref() == Some(reference.as_str()),
        "stack and reference loop under one synthesized timing"
    );
    let o = replayed.outcome();
    assert!(
        o["deadline_misses"].as_u64() > Some(30) && o["sequence_gaps"].as_u64() > Some(0),
        "misses and lost samples: {o}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
