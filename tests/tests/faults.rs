//! Faults on the wall clock (issue 7), each followed by the check that no
//! process and no iceoryx2 file of the domain is left:
//!
//! - kill -9 of controller-proc or noise-proc in the middle of a run: the
//!   plant's watchdog trips within W + 2 ticks of the kill (timed from the
//!   plant's own events) and the summary records it; restarted with the same
//!   arguments (`supervision.restart`), the process cleans up after its
//!   dead predecessor, the plant resumes and the pendulum settles again;
//!   without a restart the launcher stops the set;
//! - kill -9 of plant-proc: noise-proc, controller-proc and the recorder
//!   notice within 100 ms and exit with a line naming it;
//! - a controller that sends NaN: rejected, counted, safe state (on the wall
//!   clock and in lockstep, against the reference loop).

use std::process::{Command, Stdio};
use std::time::Duration;

use bus::message::{EventKind, PlantEvent};
use bus::os;
use stack_tests::faults::{EventWatch, first_measurement, pid_of, sigkill};
use stack_tests::reference::{Scenario, root};
use stack_tests::stack::{
    Finished, Launched, assert_nothing_left, bin_dir, exclusive, launch, run_stack, unique_domain,
};

/// The watchdog limit of these runs, ticks (the default).
const W: u64 = 20;
const PERIOD_NS: u64 = 1_000_000; // 1 kHz

/// What a kill in the middle of a run led to.
struct Aftermath {
    finished: Finished,
    /// The plant's tick when the process died.
    kill_tick: u64,
    trip: PlantEvent,
    resume: Option<PlantEvent>,
    kill_ns: u64,
}

impl Aftermath {
    fn num(&self, key: &str) -> u64 {
        let o = self.finished.outcome();
        o[key].as_u64().unwrap_or_else(|| panic!("{key} in {o}"))
    }

    fn print(&self, what: &str) {
        let ms = |e: &PlantEvent| (e.at_ns.saturating_sub(self.kill_ns)) as f64 / 1e6;
        println!(
            "{what}: killed at tick {}, trip at tick {} ({} ticks, {:.1} ms later), resume {}; {} safe ticks, {} misses, final max|q| {:.3e}",
            self.kill_tick,
            self.trip.seq,
            self.trip.seq as i64 - self.kill_tick as i64,
            ms(&self.trip),
            self.resume.map_or("none".to_owned(), |r| format!("at tick {} ({:.1} ms after the kill)", r.seq, ms(&r))),
            self.num("safe_ticks"),
            self.num("deadline_misses"),
            self.finished.outcome()["final_max_abs_q"].as_f64().unwrap_or(f64::NAN),
        );
    }
}

/// Runs the pendulum for 8 s on the wall clock with the overrides `extra`, kills
/// `program` 1.5 s in, and follows the plant's events to the trip (and the
/// resume, if `resumes`).
fn kill_mid_run(program: &str, extra: &[&str], resumes: bool) -> Aftermath {
    let launched: Launched = launch(&Scenario::pendulum_pdp(8.0), "wall", extra);
    let mut watch = EventWatch::join(&launched.domain);
    std::thread::sleep(Duration::from_millis(1500));
    let pid = pid_of(program, &launched.domain).unwrap_or_else(|| panic!("no {program} running"));
    let kill_ns = sigkill(pid);
    // (a stall of this machine before the kill may trip the watchdog too)
    let trip = watch.until(EventKind::WatchdogTrip, |e| e.at_ns >= kill_ns, Duration::from_secs(3)).expect("a trip");
    let resume =
        resumes.then(|| watch.until(EventKind::WatchdogResume, |e| e.seq > trip.seq, Duration::from_secs(3))).flatten();
    // Ticks counted on the plant's clock: a stall of this machine after the
    // kill delays the trip in time, not in ticks.
    let kill_tick = (kill_ns - watch.clock_origin_ns(PERIOD_NS)) / PERIOD_NS;
    drop(watch); // before the launcher cleans the domain
    Aftermath { finished: launched.finish(false), kill_tick, trip, resume, kill_ns }
}

/// The trip came within W + 2 ticks of the kill, and the summary has it.
fn check_trip(a: &Aftermath) {
    let stderr = a.finished.stderr();
    assert!(
        a.trip.seq >= a.kill_tick && a.trip.seq <= a.kill_tick + W + 2,
        "trip {} after kill {}",
        a.trip.seq,
        a.kill_tick
    );
    assert!(a.num("watchdog_trips") >= 1, "{stderr}");
    assert!(a.num("first_trip_tick") <= a.trip.seq, "{stderr}");
    assert!(stderr.contains(&format!("safe state (zero input) from tick {}", a.trip.seq)), "{stderr}");
}

/// Restarted, the process cleaned up after its predecessor, the plant
/// resumed and the pendulum settled again (it started at 0.05 rad).
fn check_restart(a: &Aftermath, program: &str) {
    let stderr = a.finished.stderr();
    assert_eq!(a.finished.output.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("restarted it with the same arguments"), "{stderr}");
    assert!(stderr.contains(&format!("{program}: removed what {program} (pid")), "{stderr}");
    let resume = a.resume.expect("the plant resumed");
    assert!(resume.seq > a.trip.seq);
    assert!(a.num("safe_ticks") < 1000, "safe for under a second");
    let end = a.finished.outcome()["final_max_abs_q"].as_f64().expect("number");
    assert!(end < 1e-3, "settled again: max |q| {end} at the end\n{stderr}");
    assert_eq!(a.finished.summary.as_ref().map(|s| s["completed"].clone()), Some(true.into()));
}

#[test]
fn a_killed_controller_without_restart_leaves_the_plant_safe_and_the_set_stopped() {
    let a = kill_mid_run("controller-proc", &[&format!("plant.watchdog_ticks={W}"), "plant.safe_state=zero"], false);
    a.print("controller, no restart");
    check_trip(&a);
    let stderr = a.finished.stderr();
    assert_eq!(a.finished.output.status.code(), Some(137), "the launcher reports the controller's death: {stderr}");
    assert!(stderr.contains("controller-proc is dead (pid"), "the plant names the dead peer: {stderr}");
    // Safe from the trip to the last tick.
    assert!(a.num("safe_ticks") >= a.num("ticks") - a.trip.seq, "{stderr}");
}

#[test]
fn a_killed_controller_restarted_takes_over_and_the_pendulum_settles() {
    let a = kill_mid_run("controller-proc", &[r#"supervision.restart=["controller"]"#], true);
    a.print("controller, restarted");
    check_trip(&a);
    check_restart(&a, "controller-proc");
}

#[test]
fn a_killed_noise_injector_restarted_takes_over_and_the_pendulum_settles() {
    let a = kill_mid_run("noise-proc", &[r#"supervision.restart=["noise"]"#], true);
    a.print("noise-proc, restarted");
    check_trip(&a);
    check_restart(&a, "noise-proc");
    assert!(a.finished.stderr().contains("noise-proc is dead (pid"), "{}", a.finished.stderr());
}

#[test]
fn a_controller_sending_nan_is_rejected_counted_and_the_plant_made_safe() {
    let from = 1000;
    let launched = launch(&Scenario::pendulum_pdp(3.0), "wall", &[&format!("controller.fault_nan_from={from}")]);
    let mut watch = EventWatch::join(&launched.domain);
    let rejected = watch.until(EventKind::CommandRejected, |_| true, Duration::from_secs(10)).expect("a rejection");
    let trip = watch.until(EventKind::WatchdogTrip, |e| e.seq >= from, Duration::from_secs(3)).expect("a trip");
    drop(watch);
    let finished = launched.finish(false);
    let stderr = finished.stderr();
    let o = finished.outcome();
    let num = |k: &str| o[k].as_u64().unwrap_or_else(|| panic!("{k} in {o}"));
    println!(
        "NaN from tick {from}: first rejection for tick {}, trip at tick {}, {} rejected, {} safe ticks of {}",
        rejected.seq,
        trip.seq,
        num("rejected_commands"),
        num("safe_ticks"),
        num("ticks")
    );
    assert_eq!(finished.output.status.code(), Some(0), "the plant stays in control: {stderr}");
    assert_eq!(rejected.seq, from);
    // (the first trip at or after `from`: a stall just before could bring it forward)
    assert!(trip.seq >= from && trip.seq <= from + W + 2, "trip at {}", trip.seq);
    let bad = num("ticks") - from;
    assert!(num("rejected_commands") <= bad && num("rejected_commands") >= bad * 9 / 10, "{o}");
    assert!(num("safe_ticks") >= num("ticks") - trip.seq, "safe to the end: {o}");
    assert!(stderr.contains(&format!("rejected the command for tick {from}: a value is not finite")), "{stderr}");
}

#[test]
fn a_killed_plant_is_noticed_by_every_other_process_within_100_ms() {
    let _one = exclusive();
    let domain = unique_domain("plantkill");
    let dir = std::env::temp_dir().join(format!("stack-{domain}"));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let (plant, controller) = (root().join("plants/dip-cart.toml"), root().join("controllers/dip-cart-pdp-paper.toml"));
    let common = ["--domain".to_owned(), domain.clone()];
    let spawn = |program: &str, args: Vec<String>| {
        Command::new(bin_dir().join(program))
            .args(args)
            .args(&common)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{program}: {e}"))
    };
    let files = |p: &std::path::Path| p.display().to_string();
    let peers = [
        ("recorder", vec!["--plant".into(), files(&plant), "--save".into(), files(&dir.join("run.rrd"))]),
        (
            "controller-proc",
            vec!["--plant".into(), files(&plant), "--controller".into(), files(&controller), "--rate=1000".into()],
        ),
        ("noise-proc", vec![]),
    ];
    let waiters: Vec<_> = peers
        .into_iter()
        .map(|(program, args)| {
            let child = spawn(program, args);
            std::thread::spawn(move || {
                let output = child.wait_with_output().expect("wait");
                (program, output, os::monotonic_ns())
            })
        })
        .collect();
    let mut plant_proc = spawn(
        "plant-proc",
        ["--plant", &files(&plant), "--rate=1000", "--duration=30", "--mode=wall", "--initial=0.05,0.05"]
            .map(String::from)
            .into_iter()
            .chain(["--wait-for-recorder".to_owned()])
            .collect(),
    );
    first_measurement(&domain, Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(1000));
    let kill_ns = sigkill(i32::try_from(plant_proc.id()).expect("pid"));
    plant_proc.wait().expect("reap plant-proc");
    for waiter in waiters {
        let (program, output, ended_ns) = waiter.join().expect("waiter");
        let stderr = String::from_utf8_lossy(&output.stderr);
        let ms = (ended_ns - kill_ns) as f64 / 1e6;
        println!("{program}: exited {:?} {ms:.1} ms after the plant's kill", output.status.code());
        let line = stderr.lines().find(|l| l.contains("gone without announcing")).unwrap_or_else(|| panic!("{stderr}"));
        assert!(
            line.starts_with(&format!("{program}: plant-proc: gone without announcing the end of the run")),
            "{line}"
        );
        assert_eq!(output.status.code(), Some(1), "{program}: {stderr}");
        assert!(ms < 100.0, "{program} took {ms:.1} ms");
    }
    // The processes that noticed removed the dead plant's resources; only
    // the management segment iceoryx2 keeps by design remains.
    let left = bus::cleanup::files_of(&bus::Domain::new(&domain).expect("domain"));
    assert!(left.iter().all(|f| f.to_string_lossy().ends_with("global_mgmt")), "{left:?}");
    let clean =
        Command::new(bin_dir().join("pdp-domain")).args(["clean", "--domain", &domain]).status().expect("clean");
    assert!(clean.success());
    assert_nothing_left(&domain);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Lockstep has no clock, so a restart only pauses it: kill -9 of noise-proc
/// and its restart leave the run bit for bit the undisturbed one (the plant
/// offers the waiting tick again, and the noise is a function of the tick).
#[test]
fn a_killed_noise_injector_in_lockstep_is_restarted_and_the_run_is_unchanged() {
    // 120,000 ticks: some 3 s at this machine's lockstep rate, so that the
    // kill, once the ticks flow, lands mid-run.
    let mut s = Scenario::pendulum_pdp(120.0);
    s.noise_power = 1e-9;
    let launched = launch(&s, "lockstep", &[r#"supervision.restart=["noise"]"#]);
    let since = std::time::Instant::now();
    let pid = loop {
        if let Some(pid) = pid_of("noise-proc", &launched.domain) {
            break pid;
        }
        assert!(since.elapsed() < Duration::from_secs(20), "no noise-proc");
        std::thread::sleep(Duration::from_millis(20));
    };
    first_measurement(&launched.domain, Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(100));
    sigkill(pid);
    let finished = launched.finish(false);
    let stderr = finished.stderr();
    assert_eq!(finished.output.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("noise ended with status 137: restarting it"), "killed mid-run: {stderr}");
    let (trace, outcome) = stack_tests::reference::run(&s);
    assert_eq!(finished.outcome(), &serde_json::to_value(&outcome).expect("JSON"), "{stderr}");
    assert!(finished.trace.as_deref() == Some(trace.as_str()), "the trace differs from the undisturbed run");
}

/// Lockstep runs the wall's tick policy: a rejected command is a miss (the
/// input held), 20 in a row trip the watchdog to zero input, and the run
/// equals the in-process reference loop, which calls the same policy, bit
/// for bit.
#[test]
fn in_lockstep_rejected_commands_trip_the_watchdog_as_in_the_reference_loop() {
    let from = 1000;
    let s = Scenario { fault_nan_from: Some(from), ..Scenario::pendulum_pdp(3.0) };
    let finished = run_stack(&s, "lockstep", &[]);
    let stderr = finished.stderr();
    assert_eq!(finished.output.status.code(), Some(0), "{stderr}");
    let o = finished.outcome();
    let bad = 3000 - from;
    assert_eq!((o["rejected_commands"].as_u64(), o["deadline_misses"].as_u64()), (Some(bad), Some(bad)), "{o}");
    assert_eq!((o["watchdog_trips"].as_u64(), o["first_trip_tick"].as_u64()), (Some(1), Some(from + 19)), "{o}");
    assert!(stderr.contains(&format!("safe state (zero input) from tick {}", from + 19)), "{stderr}");
    // Unforced from tick 1019 the pendulum falls: the safe state was applied.
    assert!(o["final_max_abs_q"].as_f64().expect("number") > 0.1, "{o}");
    let (trace, outcome) = stack_tests::reference::run(&s);
    assert_eq!(o, &serde_json::to_value(&outcome).expect("JSON"), "{stderr}");
    assert!(finished.trace.as_deref() == Some(trace.as_str()), "the trace differs from the reference loop's");
}
