//! Lockstep runs through the real processes (issue 4): Figs. 3 and 7 with no
//! noise, and the large structures (the 50- and 100-DOF chains, the
//! 20-storey building), reproduced bit for bit by the in-process reference
//! loop, and the same summary twice.

use stack_tests::reference::{self, Scenario};
use stack_tests::stack::{launch, launch_alongside, run_stack};

fn scenario(plant: &'static str, controller: &'static str, duration: f64, initial: &[f64]) -> Scenario {
    Scenario {
        plant,
        controller,
        rate: 1000,
        duration,
        initial: initial.to_vec(),
        noise_power: 0.0,
        seed: 1,
        velocity_noise_power: 0.0,
        velocity: controller_proc::Velocity::Sensor,
        fault_nan_from: None,
    }
}

/// Runs `s` twice in lockstep, the second time with the whole set on CPU 0
/// (`--cpu 0`, 3 times the throughput here); checks the final deviation, the
/// equality of the two runs and the tick-by-tick equality with the
/// reference loop.
fn check(s: &Scenario, bound: f64) {
    let first = run_stack(s, "lockstep", &[]);
    assert!(first.output.status.success(), "{}", first.stderr());
    let second = run_stack(s, "lockstep", &["placement.cpus=0"]);
    assert!(second.output.status.success(), "{}", second.stderr());
    let outcome = first.outcome();
    let ticks = (s.duration * f64::from(s.rate)) as u64;
    assert_eq!(outcome["ticks"], ticks);
    let end = outcome["final_max_abs_q"].as_f64().expect("number");
    assert!(end < bound, "max |q| at the end: {end} (bound {bound})");
    assert_eq!(first.outcome(), second.outcome(), "two lockstep runs differ");
    assert_eq!(first.trace, second.trace, "two lockstep traces differ");

    let (trace, reference_outcome) = reference::run(s);
    let bus_trace = first.trace.as_deref().expect("trace");
    assert_eq!(bus_trace.lines().count(), ticks as usize + 1);
    for (k, (a, b)) in bus_trace.lines().zip(trace.lines()).enumerate() {
        assert_eq!(a, b, "tick {k}: bus and in-process loop differ");
    }
    assert_eq!(outcome, &serde_json::to_value(&reference_outcome).expect("JSON"));
}

/// Fig. 7: the paper's PDP design (tau = 0.14 s, 140 taps) from (0.05, 0.05).
#[test]
fn dip_pdp_paper_design_settles_and_matches_the_reference_loop() {
    check(&scenario("plants/dip-cart.toml", "controllers/dip-cart-pdp-paper.toml", 20.0, &[0.05, 0.05]), 1e-6);
}

/// Fig. 7's baseline: LQR with Q = I, r = 1.
#[test]
fn dip_lqr_baseline_settles_and_matches_the_reference_loop() {
    check(&scenario("plants/dip-cart.toml", "controllers/dip-cart-lqr.toml", 20.0, &[0.05, 0.05]), 1e-6);
}

/// The 50-DOF chain under LQR (`stacks/chain-50-lqr.toml`): 50 coordinates
/// a sample, through the stack as through the reference loop.
#[test]
fn the_50_dof_chain_matches_the_reference_loop() {
    let mut initial = vec![0.0; 50];
    initial[49] = 0.1;
    check(&scenario("plants/chain-50.toml", "controllers/chain-50-lqr.toml", 5.0, &initial), 0.1);
}

/// The 100-DOF chain under LQR (`stacks/chain-100-lqr.toml`): 100
/// coordinates a sample, more than the bus's old fixed capacity of 64: the
/// samples are sized by the plant.
#[test]
fn the_100_dof_chain_matches_the_reference_loop() {
    let mut initial = vec![0.0; 100];
    initial[99] = 0.1;
    check(&scenario("plants/chain-100.toml", "controllers/chain-100-lqr.toml", 3.0, &initial), 0.1);
}

/// The 20-storey building, fully actuated, under the fastest-decay PDP
/// (`stacks/shear-building-20-pdp.toml`): 20 coordinates, 20 inputs and a
/// delay line of 10 ticks of 20 positions.
#[test]
fn the_20_storey_building_matches_the_reference_loop() {
    let mut initial = vec![0.0; 20];
    initial[19] = 0.01;
    check(&scenario("plants/shear-building-20.toml", "controllers/shear-building-20-pdp.toml", 2.0, &initial), 1e-6);
}

/// Fig. 3: the manipulator under the gains of Eq. (53) from (0.1, -0.1).
#[test]
fn manipulator_eq53_gains_settle_and_match_the_reference_loop() {
    check(&scenario("plants/manipulator.toml", "controllers/manipulator-paper.toml", 5.0, &[0.1, -0.1]), 1e-6);
}

/// Isolation (issue 7): two lockstep stacks run at the same time in two
/// domains give, bit for bit, the traces and outcomes each gives alone.
#[test]
fn two_stacks_in_parallel_domains_give_what_each_gives_alone() {
    let mut pdp = Scenario::pendulum_pdp(5.0);
    pdp.noise_power = 1e-8;
    let mut lqr = Scenario { controller: "controllers/dip-cart-lqr.toml", seed: 2, ..pdp.clone() };
    lqr.velocity_noise_power = 1e-8;
    let alone = [run_stack(&pdp, "lockstep", &[]), run_stack(&lqr, "lockstep", &[])];
    let first = launch(&pdp, "lockstep", &[]);
    let second = launch_alongside(&first, &lqr, "lockstep", &[]);
    let together = [first.finish(false), second.finish(false)];
    assert_ne!(together[0].domain, together[1].domain);
    for (a, b) in alone.iter().zip(&together) {
        assert!(a.output.status.success() && b.output.status.success(), "{}\n{}", a.stderr(), b.stderr());
        assert_eq!(a.outcome(), b.outcome(), "outcome alone and in parallel");
        assert!(a.trace.is_some() && a.trace == b.trace, "trace alone and in parallel");
    }
    assert_ne!(alone[0].trace, alone[1].trace, "two different runs");
}
