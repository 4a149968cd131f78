//! Wall-clock mode, briefly (CI machines are noisy: this asserts behaviour,
//! not timing): the pendulum is stabilized, every tick is accounted for,
//! latencies are measured, and the relaying processes sleep instead of
//! polling.

use stack_tests::reference::Scenario;
use stack_tests::stack::run_stack;

#[test]
fn wall_mode_stabilizes_and_accounts_for_every_tick() {
    let s = Scenario::pendulum_pdp(3.0);
    let run = run_stack(&s, "wall", &[]);
    assert!(run.output.status.success(), "{}", run.stderr());
    let summary = run.summary.as_ref().expect("summary");
    assert_eq!(summary["completed"], true);
    assert_eq!(summary["outcome"]["ticks"], 3000);
    let end = summary["outcome"]["final_max_abs_q"].as_f64().expect("number");
    assert!(end < 0.01, "not stabilized: max |q| = {end} after 3 s from 0.05");
    let latency = &summary["timing"]["loop_latency"];
    let count = latency["count"].as_u64().expect("count");
    let misses = summary["outcome"]["deadline_misses"].as_u64().expect("misses");
    assert!(count <= 3000 && count + misses >= 3000, "latencies {count}, misses {misses}");
    for p in ["p50_us", "p99_us", "p999_us", "max_us"] {
        assert!(latency[p].as_f64().expect(p) > 0.0, "{p} missing");
    }
    for program in ["noise-proc", "controller-proc"] {
        let (cpu, share) = run.cpu_of(program).unwrap_or_else(|| panic!("{program} closing line: {}", run.stderr()));
        // A poller would use ~100% of a core; a sleeper a few percent.
        assert!(share < 50.0, "{program} used {share}% of a core ({cpu} s)");
    }
}
