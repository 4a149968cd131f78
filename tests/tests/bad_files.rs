//! Broken plant and controller files given to the stack's programs
//! (controller-proc, plant-proc, the recorder): one line naming the file and
//! the field, exit status 2, no panic, before anything joins the bus.

use std::path::{Path, PathBuf};
use std::process::Command;

use stack_tests::reference::root;
use stack_tests::stack::{assert_nothing_left, bin_dir};

/// Runs `program` with `args` and checks the refusal: status 2, one line
/// starting with the program's name, every fragment of `wants`, no panic.
fn refused(program: &str, args: &[String], wants: &[&str]) {
    let out = Command::new(bin_dir().join(program)).args(args).arg("--domain=t-bad-files").output().expect(program);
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
    assert_nothing_left("t-bad-files"); // refused before joining the bus
}

#[test]
fn plant_files_are_checked_by_every_program_that_reads_one() {
    let broken = file("broken-plant.toml", "name = \"x\"\n[linear]\nmass = [[1.0]]\nstiffness = [[1.0]]\n");
    // nine coordinates: fine for the designer, too many for the bus
    let eye = |v: f64| {
        format!(
            "[{}]",
            (0..9)
                .map(|i| format!(
                    "[{}]",
                    (0..9).map(|j| if i == j { v } else { 0.0 }).map(|x| x.to_string()).collect::<Vec<_>>().join(", ")
                ))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let nine = file(
        "nine.toml",
        &format!("name = \"nine\"\n[linear]\nmass = {}\nstiffness = {}\ninput = {}\n", eye(1.0), eye(1.0), eye(1.0)),
    );
    let controller = show(&root().join("controllers/dip-cart-lqr.toml"));
    for (plant, wants) in [
        (show(&broken), vec!["broken-plant.toml", "input"]),
        (show(&nine), vec!["nine.toml", "9 coordinates and 9 inputs", "at most 8"]),
        ("no/such/plant.toml".to_owned(), vec!["no/such/plant.toml", "cannot read"]),
    ] {
        let stack = ["--rate=1000", "--duration=1", "--mode=lockstep"].map(String::from);
        let initial =
            format!("--initial={}", if plant.ends_with("nine.toml") { ["0"; 9].join(",") } else { "0".into() });
        let plant_args: Vec<String> =
            ["--plant".to_owned(), plant.clone()].into_iter().chain(stack).chain([initial]).collect();
        refused("plant-proc", &plant_args, &wants);
        let args = ["--plant", &plant, "--controller", &controller, "--rate=1000"].map(String::from);
        refused("controller-proc", &args, &wants);
        let args = ["--plant", &plant, "--save", &show(&std::env::temp_dir().join("never.rrd"))].map(String::from);
        refused("recorder", &args, &wants);
    }
    assert_nothing_left("t-bad-files");
    let _ = (std::fs::remove_file(broken), std::fs::remove_file(nine));
}
