//! The plant's watchdog on the wall clock (issue 7): kill -9 of
//! controller-proc in the middle of a run puts the plant in its safe state
//! after W consecutive missed commands, the summary records the trip, and
//! the launcher stops the set and leaves nothing of the domain behind
//! (`finish` checks), the dead controller's iceoryx2 resources included.

use std::process::Command;
use std::time::Duration;

use stack_tests::reference::Scenario;
use stack_tests::stack::launch;

#[test]
fn killing_the_controller_trips_the_watchdog_into_the_safe_state() {
    let s = Scenario::pendulum_pdp(8.0);
    let w = 20;
    let launched = launch(&s, "wall", &["--watchdog", &w.to_string(), "--safe-state", "zero"]);
    std::thread::sleep(Duration::from_millis(1500));
    let pattern = format!("controller-proc .*--domain {}$", launched.domain);
    let killed = Command::new("pkill").args(["-KILL", "-f", &pattern]).status().expect("pkill");
    assert!(killed.success(), "no controller-proc to kill");
    let finished = launched.finish(false);
    let stderr = finished.stderr();
    assert_eq!(finished.output.status.code(), Some(137), "the launcher reports the controller's death: {stderr}");
    let o = finished.outcome();
    let num = |k: &str| o[k].as_u64().unwrap_or_else(|| panic!("{k} in {o}"));
    println!(
        "ticks {}, misses {}, trips {}, first trip at tick {}, safe ticks {}",
        num("ticks"),
        num("deadline_misses"),
        num("watchdog_trips"),
        o["first_trip_tick"],
        num("safe_ticks")
    );
    assert_eq!(num("watchdog_trips"), 1, "{stderr}");
    let trip = num("first_trip_tick");
    assert!(trip > 1000 && trip < num("ticks"), "the trip comes after the kill, before the end");
    // Safe from the trip to the last tick, and the trip came with the W-th
    // consecutive miss: at least W - 1 misses before the safe ticks.
    assert_eq!(num("safe_ticks"), num("ticks") - trip);
    assert!(num("deadline_misses") >= num("safe_ticks") + w - 1);
}
