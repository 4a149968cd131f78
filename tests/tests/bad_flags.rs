//! Bad flags of every stack program and script: one line naming the flag,
//! exit status 2, no panic, nothing started. (Domains, plant-proc's run
//! flags and `--cpu` are in `bad_input.rs`.)

use std::process::Command;

use stack_tests::reference::root;
use stack_tests::stack::{bin_dir, launcher_refusing};

/// `program` (a binary of this build, or a script under `scripts/`) with
/// `args`: status 2, one line starting with `prefix`, `want` in it.
fn refused(program: &str, args: &[&str], prefix: &str, want: &str) {
    let out = if program.ends_with(".sh") {
        Command::new("bash").arg(root().join("scripts").join(program)).args(args).env("PDP_BIN", bin_dir()).output()
    } else {
        Command::new(bin_dir().join(program)).args(args).output()
    }
    .expect(program);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{program} {args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{program} {args:?}: one line: {err}");
    assert!(err.starts_with(prefix) && err.contains(want) && !err.contains("panicked"), "{program} {args:?}: {err}");
}

#[test]
fn timeouts_of_every_bus_program_must_be_positive_seconds() {
    let plant = root().join("plants/dip-cart.toml").display().to_string();
    let controller = root().join("controllers/dip-cart-lqr.toml").display().to_string();
    let programs: [(&str, Vec<&str>); 3] = [
        ("noise-proc", vec![]),
        ("controller-proc", vec!["--plant", &plant, "--controller", &controller, "--rate=1000"]),
        ("plant-proc", vec!["--plant", &plant, "--rate=1000", "--duration=1", "--mode=wall", "--initial=0,0"]),
    ];
    for (program, base) in programs {
        for (flag, value, shown) in
            [("--startup-timeout", "0", "0"), ("--silence-timeout", "nan", "NaN"), ("--silence-timeout", "-1", "-1")]
        {
            let arg = format!("{flag}={value}");
            let args: Vec<&str> = base.iter().copied().chain([arg.as_str(), "--domain=t-bad-flags"]).collect();
            refused(program, &args, &format!("{program}: {flag} {shown}"), "positive number of seconds");
        }
    }
}

#[test]
fn flags_of_noise_proc_controller_proc_and_plant_proc() {
    let plant = root().join("plants/dip-cart.toml").display().to_string();
    let controller = root().join("controllers/dip-cart-pdp-paper.toml").display().to_string();
    for (args, want) in [
        (vec!["--position-noise-power=-1"], "--position-noise-power -1: must be a finite number >= 0"),
        (vec!["--velocity-noise-power=nan"], "--velocity-noise-power NaN"),
        (vec!["--sample-time=0"], "--sample-time 0"),
        (vec!["--sample-time=1e-7"], "must be at least 1 us"),
        (vec!["--seed=x"], "--seed"),
    ] {
        refused("noise-proc", &args, "noise-proc: ", want);
    }
    let base = ["--plant", plant.as_str(), "--controller", controller.as_str()];
    for (args, want) in [
        (vec!["--rate=0"], "--rate 0"),
        (vec!["--rate=1000", "--saturation=0"], "--saturation 0: must be a positive number"),
        (vec!["--rate=1000", "--saturation=nan"], "--saturation NaN"),
        (vec!["--rate=1000", "--velocity=guess"], "--velocity"),
        (vec!["--rate=1000", "--fault-nan-from=-3"], "--fault-nan-from"),
    ] {
        let args: Vec<&str> = base.iter().copied().chain(args).collect();
        refused("controller-proc", &args, "controller-proc: ", want);
    }
    let base = ["--plant", plant.as_str(), "--mode=wall", "--initial=0,0"];
    for (args, want) in [
        (vec!["--rate=0", "--duration=1"], "--rate 0"),
        (vec!["--rate=1000", "--duration=0.0001"], "shorter than one tick"),
        (vec!["--rate=1000", "--duration=1", "--substeps=0"], "--substeps 0"),
        (
            vec!["--rate=1000", "--duration=1", "--summary=/no/such/dir/s.json"],
            "--summary /no/such/dir/s.json: its folder",
        ),
        (vec!["--rate=1000", "--duration=1", "--input-limit=0"], "--input-limit 0: must be a positive number"),
        (vec!["--rate=1000", "--duration=1", "--watchdog=-1"], "--watchdog"),
        (vec!["--rate=1000", "--duration=1", "--safe-state=brake"], "--safe-state"),
        (vec!["--rate=1000", "--duration=1", "--after-trip=maybe"], "--after-trip"),
    ] {
        let args: Vec<&str> = base.iter().copied().chain(args).collect();
        refused("plant-proc", &args, "plant-proc: ", want);
    }
}

#[test]
fn flags_of_the_launcher_and_the_domain_tool() {
    for (set, want) in [
        (r#"supervision.restart=["plant"]"#, ": supervision.restart: \"plant\": use one of controller, noise"),
        ("supervision.max_restarts=x", "--set supervision.max_restarts=x: invalid type"),
        (&format!("run.domain={}", "d".repeat(33)), ": run.domain: \"ddd"),
        ("output.record=stream:", ": output.record: \"stream:\": use save:FILE.rrd"),
    ] {
        let out = launcher_refusing(&[set]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.starts_with("pdp-stack: ") && err.contains(want), "{set}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{set}: {err}");
    }
    // The wrapper: an unknown flag, a flag without its value, a missing one.
    refused("run-stack.sh", &["--bogus", "1"], "run-stack: unknown option --bogus", "");
    refused("run-stack.sh", &["--seed"], "run-stack: --seed: needs a value", "");
    refused("run-stack.sh", &["--mode", "wall"], "pdp-stack: -:", "missing field");
    for action in ["files", "clean"] {
        refused("pdp-domain", &[action, "--domain", "../x"], "pdp-domain: --domain", "not allowed");
    }
    refused("raw-chain", &["--domain", "a b", "forward"], "raw-chain: --domain", "not allowed");
    refused("raw-chain", &["floor", "--rate", "0"], "raw-chain: --rate 0", "must be positive");
    refused(
        "raw-chain",
        &["floor", "--relay-cpu", "9999"],
        "raw-chain: --relay-cpu 9999: CPU 9999",
        "does not exist here",
    );
    for (script, args, want) in [
        (
            "bench-latency.sh",
            vec!["--placement", "spread"],
            "bench-latency: --placement \"spread\": use one of none, one, split",
        ),
        ("bench-latency.sh", vec!["--slices", "short"], "bench-latency: --slices \"short\": use one of chain, kernel"),
        ("hop-phases.sh", vec!["--slices", "short"], "hop-phases: --slices \"short\": use one of chain, kernel"),
        ("hop-trace.sh", vec!["--slices", "short"], "hop-trace: --slices \"short\": use one of chain, kernel"),
        ("hop-trace.sh", vec!["--rate", "0"], "hop-trace: --rate 0: a whole rate in Hz"),
        ("hop-footprint.sh", vec!["--windows", "3"], "hop-footprint: unknown option --windows"),
        (
            "bench-latency.sh",
            vec!["--wake-paths", "futex,poll"],
            "bench-latency: --wake-paths futex,poll: \"poll\": use one of lane, futex, fd-poll, timed-wait",
        ),
    ] {
        refused(script, &args, want, "");
    }
}

/// Wake paths, placements and CPUs (`bus::args`): an unknown name or
/// a CPU this machine does not have stops every bus program and the
/// launcher with one line, before anything joins a domain.
#[test]
fn wake_paths_placements_and_cpus_are_checked() {
    for program in ["noise-proc", "raw-chain"] {
        let args = ["--domain=t-bad-wake", "--wake-path", "eventfd"];
        let args: Vec<&str> = args.into_iter().chain((program == "raw-chain").then_some("forward")).collect();
        refused(program, &args, &format!("{program}: "), "eventfd");
        let args = ["--domain=t-bad-cpu", "--cpu", "9999"];
        let args: Vec<&str> = args.into_iter().chain((program == "raw-chain").then_some("forward")).collect();
        refused(program, &args, &format!("{program}: --cpu 9999: CPU 9999 does not exist here"), "may use CPUs");
        let args = ["--domain=t-bad-cpu", "--cpu", "1-0"];
        let args: Vec<&str> = args.into_iter().chain((program == "raw-chain").then_some("forward")).collect();
        refused(program, &args, &format!("{program}: --cpu 1-0: range 1-0 runs backwards"), "");
        for slice in ["50", "100001"] {
            let args = ["--domain=t-bad-slice", "--slice-us", slice];
            let args: Vec<&str> = args.into_iter().chain((program == "raw-chain").then_some("forward")).collect();
            let want = format!("{program}: --slice-us {slice}: must be 100 to 100000 us");
            refused(program, &args, &want, "the kernel's range for a slice");
        }
    }
    for (list, want) in [
        ("300", "--relay-slice-us 300: give two slices in us, forward then answer (300,100)"),
        ("300,x", "--relay-slice-us 300,x: give two slices"),
        ("300,99", "--relay-slice-us 99: must be 100 to 100000 us"),
    ] {
        refused(
            "raw-chain",
            &["floor", "--duration", "0.01", "--relay-slice-us", list],
            &format!("raw-chain: {want}"),
            "",
        );
    }
    for (set, want) in [
        ("placement.preset=spread", "placement.preset: \"spread\": use one of none, one, split"),
        (
            "placement.wake_path=eventfd",
            "placement.wake_path: \"eventfd\": use one of lane, futex, fd-poll, timed-wait",
        ),
        ("placement.cpus=9999", "placement.cpus: 9999: CPU 9999 does not exist here"),
        ("placement.plant=1-0", "placement.plant: 1-0: range 1-0 runs backwards"),
        ("placement.slices=short", "placement.slices: \"short\": use one of chain, kernel"),
    ] {
        let out = launcher_refusing(&[set]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(
            err.starts_with("pdp-stack: ") && err.contains(want) && err.trim_end().lines().count() == 1,
            "{set}: {err}"
        );
    }
    for (script, args, want) in [
        ("soak.sh", vec!["--duration", "x"], "soak: --duration x"),
        ("soak.sh", vec!["--rate", "0"], "soak: --rate 0"),
        ("fuzz.sh", vec!["--seconds", "0"], "fuzz: --seconds 0"),
        ("fuzz.sh", vec!["--targets", "nope"], "fuzz: --targets: no fuzz target nope"),
    ] {
        refused(script, &args, want, "");
    }
}

#[test]
fn flags_of_the_bridge() {
    let plant = root().join("plants/dip-cart.toml").display().to_string();
    let base = ["--plant", plant.as_str(), "--listen=127.0.0.1:7447", "--domain=t-bad-flags"];
    let with = |extra: &[&'static str]| -> Vec<&str> { base.iter().copied().chain(extra.iter().copied()).collect() };
    refused("pdp-bridge", &with(&["--side=desk"]), "pdp-bridge: invalid value 'desk' for '--side", "plant, controller");
    refused(
        "pdp-bridge",
        &with(&["--side=plant", "--connect=127.0.0.2:7447"]),
        "pdp-bridge: --connect:",
        "the controller's side connects",
    );
    refused("pdp-bridge", &with(&["--side=controller"]), "pdp-bridge: --connect:", "and only it");
    refused("pdp-bridge", &with(&["--side=plant", "--delay-us=-3"]), "pdp-bridge: ", "--delay-us");
    refused(
        "pdp-bridge",
        &with(&["--side=plant", "--startup-timeout=0"]),
        "pdp-bridge: --startup-timeout 0",
        "positive",
    );
    let missing = ["--side=plant", "--plant=/nowhere.toml", "--listen=127.0.0.1:7447", "--domain=t-bad-flags"];
    refused("pdp-bridge", &missing, "pdp-bridge: /nowhere.toml", "cannot read");
}
