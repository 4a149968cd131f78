//! `pdp-stack`: every stack file in `stacks/` checks and draws; bad stack
//! files are refused with their line and column; and on every way a run can
//! end (Ctrl-C during the start, the run or a restart; kill -9 of any child
//! or of the launcher itself) no process and no iceoryx2 file of the domain
//! is left, if need be after the next run of that domain cleaned up.

use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use stack_tests::faults::{first_measurement, pid_of, sigkill};
use stack_tests::reference::{Scenario, root};
use stack_tests::stack::{assert_nothing_left, launch, pdp_stack, processes_in, stack_file, unique_domain};

fn stack_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("stacks"))
        .expect("stacks/")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "the scenarios of stacks/README.md: {files:?}");
    files
}

/// Runs `pdp-stack ARGS`; its status, stdout and stderr.
fn pdp(args: &[&str]) -> (Option<i32>, String, String) {
    let out = pdp_stack().args(args).output().expect("pdp-stack");
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.code(), text(&out.stdout), text(&out.stderr))
}

#[test]
fn every_stack_file_checks_and_draws() {
    for file in stack_files() {
        let f = file.display().to_string();
        let (code, out, err) = pdp(&["check", &f]);
        assert_eq!(code, Some(0), "{f}: {err}");
        assert!(out.starts_with(&format!("{f}: ok: ")), "{out}");
        let (code, out, err) = pdp(&["graph", &f]);
        assert_eq!(code, Some(0), "{f}: {err}");
        for want in ["plant-proc", "controller-proc", "noise-proc", "pdp/controller/command", "StateSample ("] {
            assert!(out.contains(want), "{f}: {want} in\n{out}");
        }
        let (code, dot, _) = pdp(&["graph", &f, "--dot"]);
        assert_eq!(code, Some(0));
        assert!(dot.starts_with("digraph") && dot.contains("\"noise-proc\" -> \"controller-proc\""), "{dot}");
    }
}

#[test]
fn a_recording_adds_the_recorder_and_its_four_subscriptions_to_the_graph() {
    let f = root().join("stacks/cart-pdp.toml").display().to_string();
    let (code, dot, err) = pdp(&["graph", &f, "--dot", "--set", "output.record=save:x.rrd"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(dot.matches("-> \"recorder\"").count(), 4, "{dot}");
}

#[test]
fn bad_stack_files_are_refused_with_the_line_and_column() {
    let dir = std::env::temp_dir().join(format!("bad-stacks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    let good = std::fs::read_to_string(root().join("stacks/cart-pdp.toml")).expect("cart-pdp");
    let good = good.replace("../", &format!("{}/", root().display()));
    let cases = [
        ("speed.toml", good.replace("rate_hz = 1000", "rate_hz = 1000\nspeed = 2"), ":8:1: unknown field `speed`"),
        ("mode.toml", good.replace("\"wall\"", "\"fast\""), ":6:8: unknown variant `fast`"),
        ("syntax.toml", good.replace("rate_hz = 1000", "rate_hz = "), ":7:"),
        ("missing.toml", good.replace("rate_hz = 1000\n", ""), ": missing field `rate_hz` in [run]"),
        ("type.toml", good.replace("seed = 1", "seed = \"one\""), "invalid type: string \"one\""),
    ];
    for (name, text, want) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("stack file");
        let (code, _, err) = pdp(&["check", &path.display().to_string()]);
        assert_eq!(code, Some(2), "{name}: {err}");
        assert!(err.starts_with(&format!("pdp-stack: {}", path.display())) && err.contains(want), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
    }
    let f = root().join("stacks/cart-pdp.toml").display().to_string();
    for (set, want) in [
        ("run.speed=2", "--set run.speed=2: unknown field `speed`"),
        ("rate_hz=2", "--set rate_hz=2: KEY is TABLE.FIELD"),
        ("run.rate_hz", "--set run.rate_hz: use KEY=VALUE"),
        ("run.duration_s=-1", "run.duration_s: -1: must be a positive number"),
        ("plant.initial=[0.1]", "plant.initial: 1 values for the 2 coordinates"),
        ("plant.file=nowhere.toml", "nowhere.toml: file: cannot read"),
        ("run.rate_hz=625", "controller.file: "),
        ("run.mode=replay", "run.replay: mode replay needs the timing trace"),
        ("noise.sample_time_s=1e-7", "noise.sample_time_s: 0.0000001: noise-proc holds a sample at least 1 us"),
        ("run.duration_s=0.0001", "run.duration_s: 0.0001: shorter than one tick"),
        ("run.rate_hz=-5", "--set run.rate_hz=-5: invalid value: integer `-5`, expected u32"),
        ("run.rate_hz=0", "run.rate_hz: 0: must divide 1e9"),
        ("placement.cpus=9999", "placement.cpus: 9999: CPU 9999 does not exist here"),
        ("output.record_drain_ms=0", "output.record_drain_ms: 0: must be 1 to 1000 ms"),
        ("output.record_drain_ms=20", "output.record_drain_ms: 20: there is no recorder (set output.record)"),
    ] {
        let (code, _, err) = pdp(&["check", &f, "--set", set]);
        assert_eq!(code, Some(2), "{set}: {err}");
        assert!(err.starts_with("pdp-stack: ") && err.contains(want), "{set}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{set}: {err}");
    }
    // A missing field is named with its table, whichever --set completes
    // the other one.
    let skeleton = dir.join("skeleton.toml");
    std::fs::write(&skeleton, "[run]\nmode = \"wall\"\nrate_hz = 1000\nduration_s = 1.0\n[plant]\n[controller]\n")
        .expect("skeleton");
    let plant = format!("plant.file={}", root().join("plants/dip-cart.toml").display());
    let controller = format!("controller.file={}", root().join("controllers/dip-cart-lqr.toml").display());
    for (set, want) in
        [(&plant, "missing field `file` in [controller]"), (&controller, "missing field `file` in [plant]")]
    {
        let (code, _, err) =
            pdp(&["check", &skeleton.display().to_string(), "--set", "plant.initial=[0,0]", "--set", set]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains(want) && err.trim_end().lines().count() == 1, "{set}: {err}");
    }
    // A wrong type the file itself has is the file's, not a --set's, even
    // when another table's missing field hid it from the first reading.
    let typo = dir.join("typo.toml");
    let text = good.replace("rate_hz = 1000\n", "").replace("[plant]\n", "[plant]\nwatchdog_ticks = \"20\"\n");
    std::fs::write(&typo, text).expect("typo");
    let (code, _, err) = pdp(&["check", &typo.display().to_string(), "--set", "plant.initial=[0.1,0]"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(!err.contains("--set") && err.starts_with(&format!("pdp-stack: {}", typo.display())), "{err}");
    let (code, _, err) = pdp(&["check", &f, "--set", " run.rate_hz=-5"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--set  run.rate_hz=-5: invalid value: integer `-5`"), "{err}");
    let (code, _, err) = pdp(&["run", "no/such/stack.toml"]);
    assert_eq!(code, Some(2));
    assert!(err.starts_with("pdp-stack: no/such/stack.toml: cannot read the stack file"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Waits until `program` runs in `domain`: its PID.
fn running(program: &str, domain: &str) -> i32 {
    let since = Instant::now();
    loop {
        if let Some(pid) = pid_of(program, domain) {
            return pid;
        }
        assert!(since.elapsed() < Duration::from_secs(20), "no {program} in {domain}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn interrupt(pid: i32) {
    signal(pid, libc::SIGINT);
}

fn signal(pid: i32, sig: i32) {
    // SAFETY: kill(2) with a PID and a valid signal number.
    #[allow(unsafe_code)]
    let done = unsafe { libc::kill(pid, sig) };
    assert_eq!(done, 0);
}

#[test]
fn a_hangup_or_a_sigterm_stops_the_set_in_order() {
    for sig in [libc::SIGHUP, libc::SIGTERM] {
        let launched = launch(&Scenario::pendulum_pdp(30.0), "wall", &[]);
        running("noise-proc", &launched.domain);
        std::thread::sleep(Duration::from_millis(500));
        signal(launched.pid(), sig);
        let finished = launched.finish(false);
        let stderr = finished.stderr();
        assert_eq!(finished.output.status.code(), Some(130), "signal {sig}: {stderr}");
        assert!(stderr.contains(": stopping the set (plant, relays, recorder)"), "{stderr}");
        assert_eq!(finished.summary.as_ref().map(|s| s["completed"].clone()), Some(false.into()), "partial summary");
    }
}

#[test]
fn ctrl_c_during_the_start_stops_everything() {
    // A shell's background job ignores SIGINT, and so would the launcher
    // until it takes the signal: the test's own disposition is the default.
    // SAFETY: signal(2) with a valid signal number and SIG_DFL.
    #[allow(unsafe_code)]
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_DFL);
    }
    // From before the launcher takes the signals (it dies of SIGINT, having
    // started nothing) to the middle of the plant's wait for the others.
    for after_ms in [0, 5, 20, 60, 150] {
        let launched = launch(&Scenario::pendulum_pdp(30.0), "wall", &[]);
        std::thread::sleep(Duration::from_millis(after_ms));
        interrupt(launched.pid());
        let domain = launched.domain.clone();
        let finished = launched.finish(false);
        let status = finished.output.status;
        let stderr = finished.stderr();
        println!("Ctrl-C {after_ms} ms after the launch: {status}; {}", stderr.lines().next().unwrap_or("(silent)"));
        let before_main = status.signal() == Some(libc::SIGINT) && stderr.is_empty();
        assert!(status.code() == Some(130) || before_main, "after {after_ms} ms: {status}: {stderr}");
        assert_nothing_left(&domain);
    }
}

#[test]
fn ctrl_c_while_a_restart_waits_stops_everything() {
    // W = 480 ticks: the restart waits W + 20 ticks, 0.5 s.
    let sets = [r#"supervision.restart=["noise"]"#, "plant.watchdog_ticks=480"];
    let launched = launch(&Scenario::pendulum_pdp(30.0), "wall", &sets);
    running("plant-proc", &launched.domain);
    first_measurement(&launched.domain, Duration::from_secs(20));
    sigkill(running("noise-proc", &launched.domain));
    std::thread::sleep(Duration::from_millis(150));
    interrupt(launched.pid());
    let finished = launched.finish(false);
    let stderr = finished.stderr();
    assert_eq!(finished.output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("noise ended with status 137: restarting it"), "{stderr}");
    assert!(!stderr.contains("restarted it"), "interrupted before the restart: {stderr}");
}

#[test]
fn kill_9_of_the_plant_or_the_recorder_ends_as_the_rules_say_and_leaves_nothing() {
    let dir = std::env::temp_dir();
    let rrd = dir.join(format!("kill-recorder-{}.rrd", std::process::id()));
    let record = format!("output.record=save:{}", rrd.display());
    // The plant: the set stops, the launcher reports the death.
    let launched = launch(&Scenario::pendulum_pdp(30.0), "wall", &[]);
    std::thread::sleep(Duration::from_millis(1000));
    sigkill(running("plant-proc", &launched.domain));
    let finished = launched.finish(false);
    assert_eq!(finished.output.status.code(), Some(137), "{}", finished.stderr());
    assert!(finished.stderr().contains("plant failed (status 137): stopping the set"), "{}", finished.stderr());
    // The recorder: only the recording is lost.
    let launched = launch(&Scenario::pendulum_pdp(4.0), "wall", &[&record]);
    std::thread::sleep(Duration::from_millis(1500));
    sigkill(running("recorder", &launched.domain));
    let finished = launched.finish(false);
    let _ = std::fs::remove_file(&rrd);
    assert_eq!(finished.output.status.code(), Some(0), "{}", finished.stderr());
    assert!(finished.stderr().contains("the recorder ended with status 137: the run goes on unrecorded"));
    assert_eq!(finished.summary.as_ref().map(|s| s["completed"].clone()), Some(true.into()));
}

#[test]
fn a_launcher_killed_with_sigkill_takes_its_children_along_and_the_next_run_cleans_up() {
    let _one = stack_tests::stack::exclusive();
    let domain = unique_domain("sigkill-launcher");
    let dir = std::env::temp_dir().join(format!("stack-{domain}"));
    std::fs::create_dir_all(&dir).expect("scratch");
    let file = dir.join("stack.toml");
    std::fs::write(&file, stack_file(&Scenario::pendulum_pdp(60.0), "wall", &domain, &dir)).expect("stack file");
    let mut launcher = pdp_stack().arg("run").arg(&file).stderr(std::process::Stdio::null()).spawn().expect("run");
    running("controller-proc", &domain);
    running("noise-proc", &domain);
    launcher.kill().expect("kill -9 the launcher");
    let _ = launcher.wait();
    // Each child got SIGTERM from the kernel (PR_SET_PDEATHSIG) and ended.
    let since = Instant::now();
    while !processes_in(&domain).is_empty() {
        assert!(since.elapsed() < Duration::from_secs(10), "left running: {:?}", processes_in(&domain));
        std::thread::sleep(Duration::from_millis(20));
    }
    let d = bus::Domain::new(&domain).expect("domain");
    let left = bus::cleanup::files_of(&d);
    println!("after kill -9 of the launcher: no process, {} files: {left:?}", left.len());
    // The next run of that domain removes them first (once they are a
    // second old: younger ones could be a joining process's), and says so.
    std::thread::sleep(Duration::from_millis(1100));
    std::fs::write(&file, stack_file(&Scenario::pendulum_pdp(0.5), "lockstep", &domain, &dir)).expect("stack file");
    let out = pdp_stack().arg("run").arg(&file).output().expect("run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    if !left.is_empty() {
        assert!(stderr.contains(&format!("removed what an earlier run left in domain \"{domain}\"")), "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert_nothing_left(&domain);
}

#[test]
fn ps_lists_a_running_domain_with_its_processes_and_launcher() {
    let launched = launch(&Scenario::pendulum_pdp(30.0), "wall", &[]);
    let plant = running("plant-proc", &launched.domain);
    let since = Instant::now();
    let listing = loop {
        let (code, out, _) = pdp(&["ps"]);
        assert_eq!(code, Some(0));
        if out.contains(&format!("domain {}: 3 processes alive", launched.domain)) {
            break out;
        }
        assert!(since.elapsed() < Duration::from_secs(10), "{out}");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(
        listing.contains(&format!("plant-proc       pid {plant:<8} alive, under pdp-stack (pid {})", launched.pid())),
        "{listing}"
    );
    interrupt(launched.pid());
    assert_eq!(launched.finish(false).output.status.code(), Some(130));
}

#[test]
fn an_empty_set_gives_a_field_its_default_back() {
    let f = root().join("stacks/cart-pdp.toml").display().to_string();
    // cart-pdp.toml starts its window at 5 s: with 2 s runs only without it.
    let (code, _, err) = pdp(&["check", &f, "--set", "run.duration_s=2"]);
    assert_eq!(code, Some(2), "{err}");
    let (code, out, err) = pdp(&["check", &f, "--set", "run.duration_s=2", "--set", "output.window_start_s="]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("for 2 s"), "{out}");
    // A text field takes a number as text; the order of the sets is free.
    let (code, _, err) = pdp(&["check", &f, "--set", "placement.cpus=0", "--set", "run.label=7"]);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn ps_never_takes_another_programs_shared_memory_for_a_domain() {
    let foreign = PathBuf::from(format!("/dev/shm/qipcfake{}_sharedmemory", std::process::id()));
    std::fs::write(&foreign, b"not iceoryx2").expect("a foreign file");
    std::thread::sleep(Duration::from_millis(1100)); // old enough to be stale
    let (code, out, _) = pdp(&["ps", "--clean"]);
    let kept = foreign.exists();
    let _ = std::fs::remove_file(&foreign);
    assert_eq!(code, Some(0));
    assert!(kept && !out.contains("qipcfake"), "{out}");
}

/// run-stack.sh's `--rate -5` (which once started all three processes, each
/// then failing on clap's "unexpected argument") is refused before anything
/// starts, naming the field.
#[test]
fn run_stack_refuses_a_negative_rate_before_anything_starts() {
    let repo = |p: &str| root().join(p).display().to_string();
    let out = std::process::Command::new("bash")
        .arg(root().join("scripts/run-stack.sh"))
        .args(["--plant", &repo("plants/dip-cart.toml"), "--controller", &repo("controllers/dip-cart-lqr.toml")])
        .args(["--mode", "lockstep", "--rate", "-5", "--duration", "1", "--initial", "0,0", "--domain", "t-rate-5"])
        .env("PDP_BIN", stack_tests::stack::bin_dir())
        .output()
        .expect("run-stack.sh");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end(), "pdp-stack: --set run.rate_hz=-5: invalid value: integer `-5`, expected u32");
    assert_nothing_left("t-rate-5");
}

/// A second run in a domain where a stack runs is refused, naming who uses
/// it, and the first run goes on untouched.
#[test]
fn a_domain_in_use_is_refused() {
    let first = launch(&Scenario::pendulum_pdp(3.0), "wall", &[]);
    // The launcher starts noise-proc once plant-proc has joined the domain,
    // so from then on the domain is in use.
    running("noise-proc", &first.domain);
    let file = first.dir.join("second.toml");
    std::fs::write(&file, stack_file(&Scenario::pendulum_pdp(1.0), "lockstep", &first.domain, &first.dir))
        .expect("stack file");
    let (code, _, err) = pdp(&["run", &file.display().to_string()]);
    assert_eq!(code, Some(2), "{err}");
    let want = format!("pdp-stack: domain {:?} is in use by ", first.domain);
    assert!(err.starts_with(&want) && err.contains("plant-proc (pid ") && err.contains("choose another"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let done = first.finish(false);
    assert!(done.output.status.success(), "{}", done.stderr());
    assert_eq!(done.outcome()["ticks"], 3000);
}

/// `pdp-stack placement PRESET --slices NAME` (what the latency scripts
/// pin the raw chains by) gives each process the CPUs and slice a stack of
/// that preset and slices gets.
#[test]
fn the_placement_command_agrees_with_the_stacks_placement() {
    let file = root().join("stacks/cart-pdp.toml").display().to_string();
    for (preset, slices) in [("none", "chain"), ("one", "chain"), ("split", "chain"), ("one", "kernel")] {
        let (code, out, err) = pdp(&["placement", preset, "--slices", slices]);
        assert_eq!(code, Some(0), "{err}");
        let sets = [format!("placement.preset={preset}"), format!("placement.slices={slices}")];
        let (code, graph, err) = pdp(&["graph", &file, "--set", &sets[0], "--set", &sets[1]]);
        assert_eq!(code, Some(0), "{err}");
        for (role, program) in [("plant", "plant-proc"), ("controller", "controller-proc"), ("noise", "noise-proc")] {
            let line = out.lines().find_map(|l| l.strip_prefix(&format!("{role} "))).expect(&out);
            let (cpus, slice) = line.split_once(' ').expect(line);
            let mut want = if cpus == "-" { "any CPU".to_owned() } else { format!("CPU {cpus}") };
            if slice != "-" {
                want += &format!(", slice {slice} us");
            }
            let line = graph.lines().find(|l| l.trim_start().starts_with(program)).expect(&graph);
            assert!(
                line.contains(&format!("{want} ")),
                "{preset}: {role} {cpus} {slice}, but the stack's graph says {line:?}"
            );
        }
        assert_eq!(out.lines().count(), 4, "{out}");
    }
    let (_, chain, _) = pdp(&["placement", "one"]);
    assert_eq!(chain, "plant 0 -\ncontroller 0 100\nnoise 0 300\nrecorder 1 500\n", "the default: slices chain");
    let (code, _, err) = pdp(&["placement", "spread"]);
    assert_eq!(code, Some(2));
    assert_eq!(err.trim_end(), "pdp-stack: placement.preset: \"spread\": use one of none, one, split");
    let (code, _, err) = pdp(&["placement", "one", "--slices", "short"]);
    assert_eq!(code, Some(2));
    assert_eq!(err.trim_end(), "pdp-stack: placement.slices: \"short\": use one of chain, kernel");
}

/// Samples are sized by the plant, so a large plant can need more shared
/// memory than `/dev/shm` has (a container's is often 64 MiB): `check`
/// says so before anything starts. Here in a mount namespace of its own
/// with a 16 MiB `/dev/shm` (the 100-DOF chain needs about 21 MiB; 24 MiB
/// runs it); skipped, saying why, where namespaces are not allowed.
#[test]
fn a_plant_too_large_for_dev_shm_is_refused_before_anything_starts() {
    let check = |size: &str, stack: &str| {
        let script =
            format!("mount -t tmpfs -o size={size} tmpfs /dev/shm && exec \"$0\" check {stack}", stack = stack);
        std::process::Command::new("unshare")
            .args(["--mount", "sh", "-c", &script])
            .arg(stack_tests::stack::bin_dir().join("pdp-stack"))
            .current_dir(root())
            .output()
    };
    match check("1m", "stacks/cart-pdp.toml") {
        Ok(out) if out.status.code() == Some(2) => {}
        Ok(out) => {
            let why = String::from_utf8_lossy(&out.stderr);
            println!("skipped: a private /dev/shm needs a mount namespace (unshare --mount: {})", why.trim());
            return;
        }
        Err(e) => return println!("skipped: unshare: {e}"),
    }
    let out = check("16m", "stacks/chain-100-lqr.toml").expect("unshare");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(
        err.trim_end(),
        "pdp-stack: stacks/chain-100-lqr.toml: plant.file: a plant of 100 coordinates needs about 21 MiB of shared memory for its samples, and /dev/shm has 16 MiB free"
    );
    let out = check("24m", "stacks/chain-100-lqr.toml").expect("unshare");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
