//! Sensor noise through the stack: reproducible from the seed in lockstep,
//! different for different seeds, and equal to the reference loop's.

use stack_tests::reference::{self, Scenario};
use stack_tests::stack::run_stack;

fn noisy(seed: u64) -> Scenario {
    Scenario {
        plant: "plants/dip-cart.toml",
        controller: "controllers/dip-cart-pdp-paper.toml",
        rate: 1000,
        duration: 4.0,
        initial: vec![0.05, 0.05],
        noise_power: 1e-9,
        seed,
        velocity_noise_power: 0.0,
        velocity: controller_proc::Velocity::Sensor,
        fault_nan_from: None,
    }
}

#[test]
fn lockstep_noise_is_reproducible_from_the_seed() {
    let a = run_stack(&noisy(7), "lockstep", &[]);
    let b = run_stack(&noisy(7), "lockstep", &[]);
    let c = run_stack(&noisy(8), "lockstep", &[]);
    for run in [&a, &b, &c] {
        assert!(run.output.status.success(), "{}", run.stderr());
    }
    assert_eq!(a.trace, b.trace, "same seed, different runs");
    assert_eq!(a.outcome(), b.outcome());
    assert_ne!(a.trace, c.trace, "different seeds gave the same run");
    // The noise reaches the plant: the steady state is not the noiseless one.
    let rms = a.outcome()["coordinates"][0]["rms"].as_f64().expect("rms");
    assert!(rms > 1e-6, "steady-state rms {rms}: is the noise applied?");
    let (trace, _) = reference::run(&noisy(7));
    assert_eq!(a.trace.as_deref(), Some(trace.as_str()), "bus and in-process loop differ under noise");
}
