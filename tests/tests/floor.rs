//! `raw-chain floor`, the operating system's floor under the stack's loop:
//! three processes (the source and two forked relays) woken in turn by
//! futexes in shared memory. It runs in lockstep and on the clock, times
//! every tick as `raw-chain source` does, and the source waits for its
//! relays by PID before it reports success.

use std::process::Command;

use stack_tests::stack::bin_dir;

fn floor(pace: &str, rate: &str, seconds: &str) -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!("floor-{}-{pace}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    let summary = dir.join("floor.json");
    let out = Command::new(bin_dir().join("raw-chain"))
        .args(["floor", "--pace", pace, "--rate", rate, "--duration", seconds, "--summary"])
        .arg(&summary)
        .output()
        .expect("raw-chain");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v = serde_json::from_str(&std::fs::read_to_string(&summary).expect("summary")).expect("JSON");
    let _ = std::fs::remove_dir_all(&dir);
    v
}

#[test]
fn the_floor_passes_every_tick_round_three_processes() {
    let lockstep = floor("lockstep", "1000", "2");
    assert_eq!((lockstep["mode"].as_str(), lockstep["ticks"].as_u64()), (Some("floor-lockstep"), Some(2000)));
    assert_eq!(lockstep["deadline_misses"].as_u64(), Some(0));
    let p50 = lockstep["timing"]["loop_latency"]["p50_us"].as_f64().expect("p50");
    assert!(p50 > 0.0, "a round trip takes time: {p50}");
    let wall = floor("wall", "1000", "0.5");
    assert_eq!((wall["mode"].as_str(), wall["ticks"].as_u64()), (Some("floor-wall"), Some(500)));
    assert!(wall["deadline_misses"].as_u64().is_some_and(|m| m < 500), "{wall}");
}
