//! A stack across two hosts (issue 18): the plant's side (plant-proc,
//! noise-proc, a bridge) in one host, the controller's (controller-proc, a
//! bridge) in another, each a network and a mount namespace with its own
//! `/dev/shm`, joined by a veth pair; one stack file, `pdp-stack run FILE
//! --host plant` in the one, `--host controller` in the other.
//!
//! - Lockstep across the hosts equals the in-process reference loop bit for
//!   bit (noise included: it is applied on the plant's host).
//! - On the wall clock the pendulum is held at 1 kHz; an added delay
//!   (`hosts.added_delay_us`) lengthens every round trip by twice itself.
//! - A link cut for 1 s trips the plant's watchdog within W + 2 ticks of
//!   the last command that came through, on the plant's host alone; the
//!   safe state holds while the link is down, control resumes when it
//!   returns, and every process ends by itself. A killed bridge is a lost
//!   link too: the plant's host runs on, safe; the controller's launcher,
//!   whose clock it was, stops its set.
//! - Hosts with different plant files refuse each other (exit 2); a host
//!   that does not resolve, `--host` without `[hosts]` and `[hosts]`
//!   without `--host` are refused before anything starts.
//!
//! Skipped, saying why, where the machine does not allow namespaces.
//! Every process, namespace, interface and file made is gone afterwards.

use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

use plant_proc::timing::TimingTrace;
use stack_tests::hosts::{Host, Joined, end_hosts, join};
use stack_tests::reference::{self, Scenario, root};
use stack_tests::stack::{
    assert_nothing_left, bin_dir, exclusive, pdp_stack, stack_file, stack_processes, unique_domain,
};

/// The watchdog limit of these runs, ticks (the default).
const W: u64 = 20;

/// Two hosts joined by a veth pair, or why not.
fn two_hosts() -> Result<(Host, Host, Joined), String> {
    let (a, b) = (Host::new()?, Host::new()?);
    let link = join(&a, &b)?;
    Ok((a, b, link))
}

/// What the two launchers did.
struct Run {
    plant: Output,
    controller: Output,
    dir: PathBuf,
}

impl Run {
    fn stderr(&self) -> String {
        let text = |o: &Output| String::from_utf8_lossy(&o.stderr).into_owned();
        format!("plant's host:\n{}controller's host:\n{}", text(&self.plant), text(&self.controller))
    }

    fn succeeded(&self) -> bool {
        self.plant.status.success() && self.controller.status.success()
    }

    fn read(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}\n{}", self.stderr()))
    }

    fn summary(&self) -> serde_json::Value {
        serde_json::from_str(&self.read("summary.json")).expect("summary JSON")
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A launcher in `host` running its `side` of `file`.
fn launcher(host: &Host, file: &Path, side: &str, sets: &[String]) -> Child {
    host.command(bin_dir().join("pdp-stack"))
        .arg("run")
        .arg(file)
        .args(["--host", side])
        .args(sets.iter().flat_map(|s| ["--set", s.as_str()]))
        .env("PDP_BIN", bin_dir())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("pdp-stack in a host")
}

/// Waits for `child`, killing it after `limit` (a hang fails the test).
fn finish(mut child: Child, limit: Duration) -> Output {
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!("a launcher hung past {limit:?}: {}", String::from_utf8_lossy(&out.stderr));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

/// Runs `s` in `mode` across two hosts: its plant's side with the
/// overrides `plant_sets`, its controller's with `controller_sets` (`{dir}`
/// in them is the scratch folder); `during` runs while they do, given the
/// plant's host, the link and the domain. `None` where namespaces are not
/// allowed.
fn across(
    s: &Scenario,
    mode: &str,
    (plant_sets, controller_sets): (&[String], &[String]),
    during: impl FnOnce(&Host, &Joined, &str),
) -> Option<Run> {
    let (a, b, link) = match two_hosts() {
        Ok(hosts) => hosts,
        Err(why) => {
            println!("skipped: hosts on one machine need network namespaces ({why})");
            return None;
        }
    };
    let domain = unique_domain("hosts");
    let dir = std::env::temp_dir().join(format!("stack-{domain}"));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let file = dir.join("stack.toml");
    let hosts = format!("\n[hosts]\nplant = \"{}\"\ncontroller = \"{}\"\n", link.ip_a, link.ip_b);
    std::fs::write(&file, stack_file(s, mode, &domain, &dir) + &hosts).expect("stack file");
    let fill = |list: &[String]| -> Vec<String> {
        list.iter().map(|s| s.replace("{dir}", &dir.display().to_string())).collect()
    };
    let controller = launcher(&b, &file, "controller", &fill(controller_sets));
    let plant = launcher(&a, &file, "plant", &fill(plant_sets));
    during(&a, &link, &domain);
    let limit = Duration::from_secs_f64(s.duration + 40.0);
    let run = Run { plant: finish(plant, limit), controller: finish(controller, limit), dir };
    assert_nothing_left(&domain);
    end_hosts((a, b), &link, &domain);
    Some(run)
}

/// The manipulator under Eq. (53) at 100 Hz for `duration` s: undamped, so
/// the safe state (zero torque) leaves it swinging, not falling; it settles
/// again once control resumes.
fn manipulator_at_100_hz(duration: f64) -> Scenario {
    Scenario {
        plant: "plants/manipulator.toml",
        controller: "controllers/manipulator-paper.toml",
        initial: vec![0.1, -0.1],
        rate: 100,
        ..Scenario::pendulum_pdp(duration)
    }
}

fn sets(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

#[test]
fn lockstep_across_two_hosts_equals_the_reference_loop() {
    let _one = exclusive();
    let mut s = Scenario::pendulum_pdp(2.0);
    s.noise_power = 1e-8;
    let Some(run) = across(&s, "lockstep", (&[], &[]), |_, _, _| {}) else { return };
    assert!(run.succeeded(), "{}", run.stderr());
    let (trace, outcome) = reference::run(&s);
    let bus_trace = run.read("trace.csv");
    assert_eq!(bus_trace.lines().count(), 2001);
    for (k, (a, b)) in bus_trace.lines().zip(trace.lines()).enumerate() {
        assert_eq!(a, b, "tick {k}: across hosts and in-process differ");
    }
    assert_eq!(run.summary()["outcome"], serde_json::to_value(&outcome).expect("JSON"));
    let stderr = run.stderr();
    assert!(stderr.contains("pdp-bridge: plant side: 2001 sensor samples out, 2000 commands in"), "{stderr}");
    assert!(stderr.contains("pdp-bridge: controller side: 2000 commands out, 2001 sensor samples in"), "{stderr}");
}

/// `hosts.added_delay_us`: each bridge holds what it receives that long, so
/// a round trip takes at least twice as long; lockstep still equals the
/// reference loop.
#[test]
fn an_added_delay_lengthens_every_round_trip_and_changes_no_value() {
    let _one = exclusive();
    let s = Scenario::pendulum_pdp(0.5);
    let delayed = sets(&["hosts.added_delay_us=2000"]);
    let Some(run) = across(&s, "lockstep", (&delayed, &delayed), |_, _, _| {}) else { return };
    assert!(run.succeeded(), "{}", run.stderr());
    let (trace, _) = reference::run(&s);
    assert_eq!(run.read("trace.csv"), trace, "the values do not depend on the timing in lockstep");
    let summary = run.summary();
    let p50 = summary["timing"]["loop_latency"]["p50_us"].as_f64().expect("p50");
    assert!(p50 >= 4000.0, "two bridges holding 2 ms each: a round trip of {p50} us");
}

#[test]
fn a_wall_run_across_two_hosts_holds_the_pendulum_at_1_khz() {
    let _one = exclusive();
    let s = Scenario::pendulum_pdp(4.0);
    let Some(run) = across(&s, "wall", (&sets(&["output.window_start_s=2"]), &[]), |_, _, _| {}) else { return };
    assert!(run.succeeded(), "{}", run.stderr());
    let summary = run.summary();
    let (outcome, latency) = (&summary["outcome"], &summary["timing"]["loop_latency"]);
    println!(
        "1 kHz across hosts: {} misses in {} ticks, round trip p50 {} us, p99 {} us, final max|q| {}",
        outcome["deadline_misses"], outcome["ticks"], latency["p50_us"], latency["p99_us"], outcome["final_max_abs_q"]
    );
    assert_eq!(outcome["ticks"], 4000);
    assert!(outcome["final_max_abs_q"].as_f64().expect("number") < 0.02, "{}", run.stderr());
}

#[test]
fn a_cut_link_trips_the_plant_s_watchdog_and_control_resumes_when_it_returns() {
    let _one = exclusive();
    let s = manipulator_at_100_hz(8.0);
    let plant_sets = sets(&["plant.after_trip=resume", "output.timing_trace={dir}/timing.txt"]);
    let cut = |a: &Host, link: &Joined, _: &str| {
        std::thread::sleep(Duration::from_secs(3));
        a.ip(&format!("link set {} down", link.dev_a)).expect("link down");
        std::thread::sleep(Duration::from_secs(1));
        a.ip(&format!("link set {} up", link.dev_a)).expect("link up");
    };
    let Some(run) = across(&s, "wall", (&plant_sets, &[]), cut) else { return };
    let stderr = run.stderr();
    assert!(run.succeeded(), "no process failed or hung: {stderr}");
    let tick_after = |text: &str| -> u64 {
        let at = stderr.find(text).unwrap_or_else(|| panic!("{text:?} in {stderr}")) + text.len();
        stderr[at..].split(|c: char| !c.is_ascii_digit()).next().and_then(|n| n.parse().ok()).expect("a tick")
    };
    let trip = tick_after("safe state (zero input) from tick ");
    let resume = tick_after("resuming at tick ");
    assert!(stderr.contains("controller-proc runs on the controller's host, behind pdp-bridge"), "{stderr}");
    // On the plant's clock: the last command that came through before the
    // trip, and the trip within W + 2 ticks of it.
    let timing = TimingTrace::parse(Path::new("timing.txt"), &run.read("timing.txt")).expect("a timing trace");
    let last = timing.arrivals().iter().filter(|a| a.tick < trip).map(|a| a.tick).max().expect("commands before");
    let summary = run.summary();
    let outcome = &summary["outcome"];
    println!(
        "link cut 1 s at 100 Hz: last command before the cut closed tick {last}, trip at {trip} ({} ticks), resume at {resume}; {} safe ticks, {} misses, final max|q| {}",
        trip - last,
        outcome["safe_ticks"],
        outcome["deadline_misses"],
        outcome["final_max_abs_q"]
    );
    assert!(trip > last && trip <= last + W + 2, "trip {trip} after the last command at {last}");
    // Safe while the link was down (1 s: 100 ticks, W of them before the trip).
    let safe = outcome["safe_ticks"].as_u64().expect("safe ticks");
    assert!(resume > trip && safe >= 100 - W - 10, "{safe} safe ticks, resume {resume}: {stderr}");
    assert_eq!(outcome["watchdog_trips"], 1, "{stderr}");
    let end = outcome["final_max_abs_q"].as_f64().expect("number");
    assert!(end < 1e-3, "settled again after the cut: max |q| {end}\n{stderr}");
}

#[test]
fn a_killed_bridge_is_a_lost_link_the_plant_stays_safe_and_nothing_hangs() {
    let _one = exclusive();
    let s = manipulator_at_100_hz(6.0);
    let kill = |_: &Host, _: &Joined, domain: &str| {
        std::thread::sleep(Duration::from_secs(3));
        let bridge = stack_processes(domain)
            .into_iter()
            .find(|(_, cmdline)| cmdline.contains("--side=controller"))
            .expect("the controller's bridge");
        stack_tests::faults::sigkill(bridge.0);
    };
    let Some(run) = across(&s, "wall", (&[], &[]), kill) else { return };
    let stderr = run.stderr();
    // The plant's host runs to the end, safe from the trip on.
    assert_eq!(run.plant.status.code(), Some(0), "{stderr}");
    let outcome = &run.summary()["outcome"];
    assert_eq!(outcome["ticks"], 600, "{stderr}");
    assert!(outcome["watchdog_trips"].as_u64() >= Some(1), "{stderr}");
    assert!(stderr.contains("pdp-bridge: the controller's host has left"), "{stderr}");
    // The controller's: its clock is gone, so its launcher stops the set at
    // once, with the bridge's status.
    assert_eq!(run.controller.status.code(), Some(137), "the killed bridge's status: {stderr}");
    assert!(stderr.contains("pdp-stack: bridge failed (status 137): stopping the set"), "{stderr}");
    assert!(stderr.contains("controller-proc: terminated: "), "{stderr}");
}

#[test]
fn hosts_with_different_plant_files_refuse_each_other() {
    let _one = exclusive();
    let s = Scenario::pendulum_pdp(2.0);
    let at = |p: &str| root().join(p).display().to_string();
    let other = [
        format!("plant.file={}", at("plants/manipulator.toml")),
        format!("controller.file={}", at("controllers/manipulator-paper.toml")),
        "plant.initial=[0.1,-0.1]".to_owned(),
    ];
    let Some(run) = across(&s, "lockstep", (&[], &other), |_, _, _| {}) else { return };
    let stderr = run.stderr();
    for (out, line) in [
        (&run.plant, "pdp-bridge: the controller's host runs another plant than "),
        (&run.controller, "pdp-bridge: the plant's host runs another plant than "),
    ] {
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(line), "{line:?} in {stderr}");
    }
    assert!(stderr.contains("start both hosts with the same plant file"), "{stderr}");
}

/// `pdp-stack ARGS` on the pendulum's stack file with `[hosts]` as given.
fn refused(hosts: &str, args: &[&str]) -> (Option<i32>, String) {
    let dir = std::env::temp_dir();
    let file = dir.join(format!("hosts-{}-{}.toml", std::process::id(), args.join("").len() + hosts.len()));
    let text = stack_file(&Scenario::pendulum_pdp(1.0), "lockstep", "t-hosts-refused", &dir) + hosts;
    std::fs::write(&file, text).expect("stack file");
    let out = pdp_stack().arg(args[0]).arg(&file).args(&args[1..]).output().expect("pdp-stack");
    let _ = std::fs::remove_file(&file);
    (out.status.code(), String::from_utf8_lossy(&out.stderr).trim().to_owned())
}

#[test]
fn a_host_that_does_not_resolve_and_a_missing_side_are_refused_before_anything_starts() {
    let unknown = "\n[hosts]\nplant = \"nowhere.invalid\"\ncontroller = \"127.0.0.2\"\n";
    for args in [&["check"][..], &["run", "--host", "plant"], &["run", "--host", "controller"]] {
        let (code, line) = refused(unknown, args);
        assert_eq!(code, Some(2), "{args:?}: {line}");
        assert_eq!(line.lines().count(), 1, "{line}");
        assert!(line.contains(r#": hosts.plant: "nowhere.invalid": does not resolve ("#), "{line}");
    }
    let two = "\n[hosts]\nplant = \"127.0.0.1\"\ncontroller = \"127.0.0.2\"\n";
    let (code, line) = refused(two, &["run"]);
    assert_eq!(code, Some(2));
    assert!(
        line.ends_with(
            "[hosts]: this stack runs on two hosts: start it on each with --host plant and --host controller"
        ),
        "{line}"
    );
    let (code, line) = refused(two, &["run", "--host", "desk"]);
    assert_eq!((code, line.as_str()), (Some(2), "pdp-stack: --host desk: use plant or controller"));
    let (code, line) = refused("", &["run", "--host", "plant"]);
    assert_eq!(code, Some(2));
    assert!(line.contains("has no [hosts] table (one host runs the whole stack: leave --host out)"), "{line}");
    let (code, line) = refused(two, &["check"]);
    assert_eq!(code, Some(0), "{line}");
    let (code, out) = refused(two, &["graph", "--host", "controller"]);
    assert_eq!(code, Some(0), "{out}");
}
