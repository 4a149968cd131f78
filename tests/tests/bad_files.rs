//! Broken plant and controller files given to the stack's programs
//! (controller-proc, plant-proc, the recorder): one line naming the file and
//! the field, exit status 2, no panic, before anything joins the bus.

use std::path::{Path, PathBuf};
use std::process::Command;

use stack_tests::reference::root;
use stack_tests::stack::{assert_nothing_left, bin_dir, launcher_refusing};

/// Runs `program` with `args` in a domain of this test's own and checks
/// the refusal: status 2, one line starting with the program's name, every
/// fragment of `wants`, no panic.
fn refused(program: &str, args: &[String], wants: &[&str]) {
    let out =
        Command::new(bin_dir().join(program)).args(args).arg(format!("--domain={}", domain())).output().expect(program);
    check_refusal(program, args, &out, wants);
}

/// This test's domain (the tests of this file run in parallel, and each
/// checks that its own refusals left nothing).
fn domain() -> String {
    let id = format!("{:?}", std::thread::current().id());
    format!("t-bad-files-{}", id.trim_start_matches("ThreadId(").trim_end_matches(')'))
}

/// [`refused`] for a program that joins no bus (no `--domain`).
fn refused_plain(program: &str, args: &[String], wants: &[&str]) {
    let out = Command::new(bin_dir().join(program)).args(args).output().expect(program);
    check_refusal(program, args, &out, wants);
}

fn check_refusal(program: &str, args: &[String], out: &std::process::Output, wants: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{program} {args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.starts_with(&format!("{program}: ")) && !err.contains("panicked"), "{err}");
    for w in wants {
        assert!(err.contains(w), "{program} {args:?}: want {w:?} in {err}");
    }
}

/// A scratch file ending in `name` holding `text` (remove it after use).
fn file(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("bad-files-{}-{name}", std::process::id()));
    std::fs::write(&path, text).expect("write");
    path
}

fn show(p: &Path) -> String {
    p.display().to_string()
}

const DIP: &str = "plants/dip-cart.toml";
const GAINS: &str = "position_gain = [[13.4, -22.5]]\ndelayed_gain = [[-13.4, 22.5]]\n";

/// controller-proc with the pendulum and the controller file `text`.
fn controller_refused(name: &str, text: &str, wants: &[&str]) {
    let path = file(name, text);
    let args = ["--plant", &show(&root().join(DIP)), "--controller", &show(&path), "--rate=1000"].map(String::from);
    let mut wants = wants.to_vec();
    wants.push(name);
    refused("controller-proc", &args, &wants);
    let _ = std::fs::remove_file(path);
}

#[test]
fn broken_controller_files_are_refused_naming_the_field() {
    let head = "plant = \"dip-cart\"\ndof = 2\ninputs = 1\n";
    controller_refused("syntax.toml", "plant = \"dip-cart\"\ndof = 2\ninputs = [\n", &["line"]);
    controller_refused("unknown-key.toml", &format!("{head}gain = 3\n[pdp]\ntau_s = 0.14\n{GAINS}"), &["gain"]);
    controller_refused(
        "missing-key.toml",
        &format!("plant = \"x\"\ndof = 2\n[pdp]\ntau_s = 0.14\n{GAINS}"),
        &["inputs"],
    );
    controller_refused("no-law.toml", head, &["exactly one of [pdp] and [lqr]"]);
    let lqr = "[lqr]\nstate_gain = [[1.0, 2.0, 3.0, 4.0]]\n";
    controller_refused("two-laws.toml", &format!("{head}{lqr}[pdp]\ntau_s = 0.14\n{GAINS}"), &["exactly one"]);
    controller_refused(
        "zero-dof.toml",
        "plant = \"x\"\ndof = 0\ninputs = 1\n[lqr]\nstate_gain = [[1.0]]\n",
        &["dof/inputs"],
    );
    controller_refused(
        "k-shape.toml",
        &format!("{head}[lqr]\nstate_gain = [[1.0, 2.0, 3.0]]\n"),
        &["lqr.state_gain", "columns"],
    );
    let p_shape = "[pdp]\ntau_s = 0.14\nposition_gain = [[13.4]]\ndelayed_gain = [[-13.4, 22.5]]\n";
    controller_refused("p-shape.toml", &format!("{head}{p_shape}"), &["pdp.position_gain", "columns"]);
    let nan_gain = "[pdp]\ntau_s = 0.14\nposition_gain = [[nan, 1.0]]\ndelayed_gain = [[-13.4, 22.5]]\n";
    controller_refused("nan-gain.toml", &format!("{head}{nan_gain}"), &["pdp.position_gain", "not a finite number"]);
    controller_refused("negative-tau.toml", &format!("{head}[pdp]\ntau_s = -0.14\n{GAINS}"), &["pdp.tau_s", "> 0"]);
    controller_refused(
        "year-tau.toml",
        &format!("{head}[pdp]\ntau_s = 3.15e7\n{GAINS}"),
        &["pdp.tau_s", "at most 1000000 ticks"],
    );
    let args = ["--plant", &show(&root().join(DIP)), "--controller", "no/such/controller.toml", "--rate=1000"];
    refused("controller-proc", &args.map(String::from), &["no/such/controller.toml", "cannot read"]);
    assert_nothing_left(&domain()); // refused before joining the bus
}

#[test]
fn plant_files_are_checked_by_every_program_that_reads_one() {
    let broken = file("broken-plant.toml", "name = \"x\"\n[linear]\nmass = [[1.0]]\nstiffness = [[1.0]]\n");
    let controller = show(&root().join("controllers/dip-cart-lqr.toml"));
    for (plant, wants) in [
        (show(&broken), vec!["broken-plant.toml", "input"]),
        ("no/such/plant.toml".to_owned(), vec!["no/such/plant.toml", "cannot read"]),
    ] {
        let stack = ["--rate=1000", "--duration=1", "--mode=lockstep"].map(String::from);
        let initial = "--initial=0".to_owned();
        let plant_args: Vec<String> =
            ["--plant".to_owned(), plant.clone()].into_iter().chain(stack).chain([initial]).collect();
        refused("plant-proc", &plant_args, &wants);
        let args = ["--plant", &plant, "--controller", &controller, "--rate=1000"].map(String::from);
        refused("controller-proc", &args, &wants);
        let args = ["--plant", &plant, "--save", &show(&std::env::temp_dir().join("never.rrd"))].map(String::from);
        refused("recorder", &args, &wants);
        let out = launcher_refusing(&[&format!("plant.file={plant}")]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "pdp-stack, {plant}: {err}");
        assert!(err.starts_with("pdp-stack: ") && wants.iter().all(|w| err.contains(w)), "pdp-stack: {err}");
    }
    assert_nothing_left(&domain());
    let _ = std::fs::remove_file(broken);
}

/// Timing traces and timing models: a trace of another run (another rate,
/// too few ticks), a truncated or corrupt one, and a model with a negative
/// latency or a probability above 1, each refused by the program that
/// reads it before anything joins the bus.
#[test]
fn timing_traces_and_models_of_another_run_or_broken_are_refused() {
    let trace = |rate: u32, ticks: u64| {
        let mut text = format!(
            "# pdp-timing-trace 1\n# rate_hz {rate}\n# ticks {ticks}\n# mode wall\ntick,late_ns,state,arrivals\n"
        );
        let period = 1_000_000_000 / u64::from(rate);
        for k in 0..ticks {
            text += &format!("{k},1000,on-time,{k}@{}\n", period / 10);
        }
        text
    };
    let good = trace(1000, 1000);
    let cases = [
        (
            "other-rate.timing",
            trace(2000, 2000),
            vec!["other-rate.timing", "recorded at 2000 Hz, but this run is at 1000 Hz"],
        ),
        ("short.timing", trace(1000, 500), vec!["short.timing", "holds 500 ticks, but this run has 1000"]),
        ("truncated.timing", good[..good.len() - 300].to_owned(), vec!["truncated.timing", "truncated"]),
        (
            "corrupt.timing",
            good.replace("500,1000,on-time,500@", "500,1000,on-time,900@"),
            vec!["corrupt.timing", "line 506", "before its tick began"],
        ),
    ];
    for (name, text, wants) in cases {
        let path = file(name, &text);
        let args =
            ["--plant", &show(&root().join(DIP)), "--rate=1000", "--duration=1", "--initial=0,0", "--mode=replay"]
                .map(String::from)
                .into_iter()
                .chain(["--replay".to_owned(), show(&path)])
                .collect::<Vec<_>>();
        refused("plant-proc", &args, &wants);
        let _ = std::fs::remove_file(path);
    }
    let plant_args =
        ["--plant", &show(&root().join(DIP)), "--rate=1000", "--duration=1", "--initial=0,0"].map(String::from);
    let with =
        |extra: &[&str]| plant_args.iter().cloned().chain(extra.iter().map(|s| (*s).to_owned())).collect::<Vec<_>>();
    refused("plant-proc", &with(&["--mode=replay"]), &["--mode replay needs --replay FILE"]);
    refused("plant-proc", &with(&["--mode=lockstep", "--replay=x.timing"]), &["--replay: only with --mode replay"]);
    for (name, text, wants) in [
        ("negative.toml", "[latency_us]\nconstant = -5.0\n", vec!["negative.toml: latency_us: constant -5"]),
        (
            "above-one.toml",
            "[latency_us]\nconstant = 5.0\n[misses]\nprobability = 1.5\nlate_by_us = { constant = 1.0 }\n",
            vec!["above-one.toml: misses.probability: 1.5: must be in [0, 1]"],
        ),
    ] {
        let path = file(name, text);
        let args =
            ["synth", "--model", &show(&path), "--rate=1000", "--duration=1", "--out", "/dev/null"].map(String::from);
        refused_plain("pdp-timing", &args, &wants);
        let _ = std::fs::remove_file(path);
    }
    refused_plain(
        "pdp-timing",
        &["synth", "--miss-probability=2", "--rate=1000", "--duration=1", "--out=/dev/null"].map(String::from),
        &["--miss-probability 2"],
    );
    let (a, b) = (file("a.timing", &trace(1000, 10)), file("b.timing", &trace(500, 10)));
    refused_plain(
        "pdp-timing",
        &["fit".into(), show(&a), show(&b), "--out=/dev/null".into()],
        &["different rates (1000 and 500 Hz)"],
    );
    let _ = (std::fs::remove_file(a), std::fs::remove_file(b));
    assert_nothing_left(&domain());
}

/// Processes started with different plant files meet in one domain. The
/// plant's handshake refuses a controller whose commands have another size
/// (the cart has 1 input, the manipulator's controller sends 2); a
/// controller of another number of coordinates (the 50-DOF chain's, 1
/// input like the cart) drops the cart's samples and says so once, and the
/// plant's watchdog makes it safe.
#[test]
fn processes_of_different_plants_in_one_domain_are_told_apart() {
    use std::process::Stdio;
    let d = domain();
    let spawn = |program: &str, args: Vec<String>| {
        Command::new(bin_dir().join(program))
            .args(args)
            .arg(format!("--domain={d}"))
            .stderr(Stdio::piped())
            .spawn()
            .expect(program)
    };
    let path = |p: &str| show(&root().join(p));
    let plant = |mode: &str| {
        let args = ["--rate=1000", "--duration=0.5", "--initial=0.01,0", &format!("--mode={mode}")];
        spawn("plant-proc", ["--plant".to_owned(), path(DIP)].into_iter().chain(args.map(String::from)).collect())
    };
    let others = |plant_file: &str, controller_file: &str| {
        let controller = ["--plant", &path(plant_file), "--controller", &path(controller_file), "--rate=1000"];
        [spawn("noise-proc", vec![]), spawn("controller-proc", controller.map(String::from).to_vec())]
    };
    let stderr = |out: std::process::Output| String::from_utf8_lossy(&out.stderr).into_owned();

    let mismatched = plant("lockstep");
    let relays = others("plants/manipulator.toml", "controllers/manipulator-lqr.toml");
    let out = mismatched.wait_with_output().expect("plant-proc");
    let err = stderr(out.clone());
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("controller-proc publishes commands of 2 inputs, but this plant has 1"), "{err}");
    for mut relay in relays {
        let _ = relay.kill(); // they would wait for a first sample that never comes
        let _ = relay.wait();
    }

    let other_size = plant("wall");
    let [noise, controller] = others("plants/chain-50.toml", "controllers/chain-50-lqr.toml");
    let out = other_size.wait_with_output().expect("plant-proc");
    let err = stderr(out.clone());
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("watchdog: no on-time command for 20 ticks"), "{err}");
    let controller_err = stderr(controller.wait_with_output().expect("controller-proc"));
    // The first sample it reads: the newest when it looks (a board).
    let said = ": a sample of 2 coordinates (4 values) for a controller of 50: not answered";
    assert_eq!(controller_err.matches(said).count(), 1, "{controller_err}");
    assert!(controller_err.contains("controller-proc: tick "), "{controller_err}");
    noise.wait_with_output().expect("noise-proc");
    let _ = Command::new(bin_dir().join("pdp-domain")).args(["clean", "--domain", &d]).output();
    assert_nothing_left(&d);
}
