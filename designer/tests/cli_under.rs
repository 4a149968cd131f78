//! `pdp-design` on the paper's §4.2 (double inverted pendulum on a cart):
//! the acceptance figures of the under-actuated design, and its bad input.

mod common;

use common::{bad, json, num, plant, run};
use serde_json::Value;

fn dip() -> String {
    plant("dip-cart.toml")
}

fn scratch(name: &str, text: &str) -> std::path::PathBuf {
    common::scratch("cli-under", name, text)
}

#[test]
fn under_reproduces_eqs_62_to_64() {
    let v = json(&["under", "--plant", &dip(), "--kdp", "13.4,-22.5", "--tau", "0.14", "--format", "json"]);
    let kp = &v["kp"][0];
    println!("kp = {kp} (Eq. 62: [41.0562, -32.4579]); omega = {} (Eq. 63: [1.5112, 10.6642])", v["omega"]);
    assert!((num(&kp[0]) - 41.0562).abs() < 5e-4 && (num(&kp[1]) + 32.4579).abs() < 5e-4);
    assert!((num(&v["omega"][0]) - 1.5112).abs() < 5e-4 && (num(&v["omega"][1]) - 10.6642).abs() < 5e-4);
    // Eq. (64), up to a positive factor each: -1.42 k1 - 1.34 k2 > 0 (1.5112), 5.26 k1 + 1.29 k2 > 0 (10.6642).
    for (s, want) in v["sensitivity"].as_array().expect("sensitivity").iter().zip([[-1.42, -1.34], [5.26, 1.29]]) {
        let c: Vec<f64> = s["coeffs"].as_array().expect("coeffs").iter().map(num).collect();
        println!("omega {}: coeffs {c:?} vs Eq. (64) {want:?}", s["omega"]);
        assert!(c[0] / want[0] > 0.0 && (c[1] / c[0] / (want[1] / want[0]) - 1.0).abs() < 0.02);
    }
    assert_eq!(v["kdp_feasible"], Value::Bool(true));
    assert!(num(&v["abscissa"]) < 0.0);
    let interval = v["stable_interval"].as_array().expect("a stable interval holds tau");
    assert!(num(&interval[0]) < 0.14 && 0.14 < num(&interval[1]));
    let crit = v["critical_delays"].as_array().expect("critical delays");
    assert!((num(&crit[0]["tau"]) - num(&interval[1])).abs() < 1e-12, "the first crossing ends the interval");
    assert_eq!(crit[0]["direction"], "destabilizing");
}

#[test]
fn sweep_draws_fig6_and_agrees_with_roots() {
    let v = common::fig6_sweep();
    let tau: Vec<f64> = v["tau"].as_array().expect("tau").iter().map(num).collect();
    let curve = &v["curves"][0];
    let a: Vec<f64> = curve["abscissa"].as_array().expect("abscissa").iter().map(num).collect();
    assert_eq!(a.len(), 301);
    println!(
        "abscissa(0) = {}, minimum {} at tau = {}, zero crossings {}",
        a[0], curve["min_abscissa"], curve["min_tau"], curve["zero_crossings"]
    );
    assert!(a[0].abs() < 1e-9, "starts on the imaginary axis");
    assert!((num(&curve["min_tau"]) - 0.14).abs() <= 0.005, "minimum near 0.14");
    let crossings = curve["zero_crossings"].as_array().expect("crossings");
    assert_eq!(crossings.len(), 1, "crosses 0 once more before 0.3");
    // At any tau the sweep agrees with `roots` on a controller file of that delay.
    let kp: Vec<f64> = v["kp"].as_array().expect("kp").iter().map(num).collect();
    for i in [20, 100, 140, 200, 280] {
        let text = format!(
            "plant = \"dip-cart\"\ndof = 2\ninputs = 1\n[pdp]\ntau_s = {}\nposition_gain = [[{}, {}]]\ndelayed_gain = [[-13.4, 22.5]]\n",
            tau[i],
            kp[0] + 13.4,
            kp[1] - 22.5
        );
        let file = scratch(&format!("tau{i}.toml"), &text);
        let r = json(&["roots", "--plant", &dip(), "--controller", file.to_str().expect("utf-8"), "--format", "json"]);
        println!("tau {}: sweep {} roots {}", tau[i], a[i], r["abscissa"]);
        assert!((num(&r["abscissa"]) - a[i]).abs() < 1e-8);
    }
}

#[test]
fn the_sweep_is_the_one_before_issue_15() {
    // tests/data/fig6_sweep_before_issue15.json: the 301-point sweep of the
    // designer before the certified continuation (make_fig6_sweep_reference.sh).
    let path = format!(
        "{}/tests/data/fig6_sweep_before_issue15.json",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    );
    let before: Value = serde_json::from_str(&std::fs::read_to_string(path).expect("reference")).expect("JSON");
    let now = common::fig6_sweep();
    let (tau, alpha) = (&now["tau"], &now["curves"][0]["abscissa"]);
    assert_eq!(tau.as_array().map(Vec::len), Some(301));
    let mut worst = 0.0_f64;
    for i in 0..301 {
        assert_eq!(num(&tau[i]), num(&before["tau"][i]));
        worst = worst.max((num(&alpha[i]) - num(&before["abscissa"][i])).abs());
    }
    println!("largest difference from the sweep before issue 15: {worst:.2e}");
    assert!(worst <= 1e-10);
}

#[test]
fn region_lqr_and_roots_write_their_files() {
    let svg = scratch("fig5.svg", "");
    let v = json(&["region", "--plant", &dip(), "--out", svg.to_str().expect("utf-8"), "--format", "json"]);
    assert_eq!(v["mark_feasible"], Value::Bool(true), "the paper's Kdp lies in its Fig. 5 region");
    assert!(std::fs::read_to_string(&svg).expect("svg").contains("<svg"));
    let lqr = scratch("lqr.toml", "");
    let v = json(&["lqr", "--plant", &dip(), "--out", lqr.to_str().expect("utf-8"), "--format", "json"]);
    assert!(num(&v["abscissa"]) < 0.0);
    let r = json(&["roots", "--plant", &dip(), "--controller", lqr.to_str().expect("utf-8"), "--format", "json"]);
    assert_eq!(r["stable"], Value::Bool(true));
    assert!((num(&r["abscissa"]) - num(&v["abscissa"])).abs() < 1e-9);
    // Padé is labelled approximate, and close at a high order (O11).
    let paper = format!(
        "{}/../controllers/dip-cart-pdp-paper.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    );
    let exact = json(&["roots", "--plant", &dip(), "--controller", &paper, "--format", "json"]);
    let pade = json(&["roots", "--plant", &dip(), "--controller", &paper, "--method", "pade:6", "--format", "json"]);
    assert_eq!(pade["approximate"], Value::Bool(true));
    println!("abscissa exact {} pade:6 {}", exact["abscissa"], pade["abscissa"]);
    assert!((num(&exact["abscissa"]) - num(&pade["abscissa"])).abs() < 1e-6);
}

#[test]
fn bad_input_of_the_under_actuated_commands() {
    // Mode 2 is unstable (s^2 = 2) and the input cannot reach it.
    let uncontrollable = scratch(
        "uncontrollable.toml",
        "[linear]\nmass = [[1.0, 0.0], [0.0, 1.0]]\nstiffness = [[-1.0, 0.0], [0.0, -2.0]]\ninput = [[1.0], [0.0]]\n",
    );
    bad(
        &["under", "--plant", uncontrollable.to_str().expect("utf-8"), "--kdp", "1,1"],
        &["uncontrollable.toml", "cannot be stabilized"],
    );
    bad(&["lqr", "--plant", uncontrollable.to_str().expect("utf-8")], &["uncontrollable.toml", "LQR"]);
    bad(
        &["under", "--plant", &dip(), "--kdp", "-13.4,22.5", "--tau", "0.14"],
        &["--kdp", "inequality 1 of Eq. (36)", "kdp1"],
    );
    bad(
        &["under", "--plant", &dip(), "--kdp", "13.4,-22.5", "--tau", "0.25"],
        &["--tau 0.25", "not asymptotically stable", "(0.000000, 0.198627)"],
    );
    bad(&["under", "--plant", &dip(), "--kdp", "13.4"], &["--kdp", "2 (m x n)"]);
    // A delay far beyond the plant's time scale: no bogus abscissa.
    bad(
        &["under", "--plant", &dip(), "--kdp", "13.4,-22.5", "--tau", "1e9"],
        &["--tau 1000000000", "beyond what the spectrum engine resolves", "(0.000000, 0.198627)"],
    );
    // A plant too large for the search budget of --optimize (101 unknowns).
    bad(
        &["under", "--plant", &plant("chain-100.toml"), "--optimize"],
        &["--optimize", "chain-100.toml", "101 unknowns", "search budget of 64"],
    );
    let manipulator = format!(
        "{}/../controllers/manipulator-paper.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    );
    bad(
        &["roots", "--plant", &dip(), "--controller", &manipulator],
        &["manipulator-paper.toml", "dof/inputs", "plant has 2 and 1"],
    );
    bad(&["sweep", "--plant", &dip(), "--kdp", "1,2,3", "--tau-max", "0.3"], &["--kdp", "has 3 values"]);
    bad(&["under", "--plant", &dip(), "--q", "1,2"], &["--q", "1 or 4 values"]);
    bad(&["linearize", "--plant", &dip(), "--format", "csv"], &["--format csv"]);
    let manipulator_plant = format!(
        "{}/../plants/manipulator.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    );
    bad(&["region", "--plant", &manipulator_plant, "--out", "x.svg"], &["manipulator.toml", "m n = 2"]);
}

fn controller(name: &str) -> String {
    format!(
        "{}/../controllers/{name}",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    )
}

/// `pdp-design noise`: the paper's PDP and the LQR baseline at power 1e-9
/// (the figures the exact digital model confirms to 1e-4, see
/// noise_covariance.rs), RMS scaling as sqrt(P), and its bad input.
#[test]
fn noise_predicts_the_steady_state_rms() {
    let at = |power: &str, velocity: &str| {
        json(&[
            "noise",
            "--plant",
            &dip(),
            "--controller",
            &controller("dip-cart-pdp-paper.toml"),
            "--controller",
            &controller("dip-cart-lqr.toml"),
            &format!("--position-noise-power={power}"),
            &format!("--velocity-noise-power={power}"),
            "--velocity",
            velocity,
            "--format",
            "json",
        ])
    };
    let v = at("1e-9", "sensor");
    let theta1 = |v: &Value, i: usize| num(&v[i]["position_rms"][0]);
    println!("theta1 rms: PDP {}, LQR {}", theta1(&v, 0), theta1(&v, 1));
    assert!((theta1(&v, 0) / 1.23267e-3 - 1.0).abs() < 1e-4 && (theta1(&v, 1) / 4.31023e-4 - 1.0).abs() < 1e-4);
    assert_eq!((v[0]["velocity"].as_str(), v[1]["velocity"].as_str()), (Some("none"), Some("sensor")));
    // Latency as an input delay (the frequency method; the sampled one takes
    // only latencies below a tick): 5 ms costs the paper's PDP about 6% in
    // theta1; 20 ms destabilizes the loop.
    let late = |latency: &str| {
        run(&[
            "noise",
            "--method",
            "frequency",
            "--plant",
            &dip(),
            "--controller",
            &controller("dip-cart-pdp-paper.toml"),
            "--position-noise-power=1e-9",
            &format!("--latency={latency}"),
            "--format",
            "json",
        ])
    };
    let slow: Value = serde_json::from_slice(&late("0.005").stdout).expect("JSON");
    let factor = num(&slow[0]["position_rms"][0]) / theta1(&v, 0);
    assert!(factor > 1.05 && factor < 2.0, "5 ms of latency: factor {factor}");
    let unstable = late("0.02");
    assert_eq!(unstable.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unstable.stderr).contains("not asymptotically stable"));
    let w = at("1e-7", "difference");
    assert!((theta1(&w, 0) / theta1(&v, 0) - 10.0).abs() < 1e-6, "sqrt(P) scaling");
    assert!((theta1(&w, 1) / 5.7490e-3 - 1.0).abs() < 1e-4, "differenced LQR (the frequency integral: 5.7498e-3)");
}

#[test]
fn noise_bad_input() {
    let pdp = controller("dip-cart-pdp-paper.toml");
    bad(
        &["noise", "--plant", &dip(), "--controller", &pdp, "--position-noise-power=-1"],
        &["--position-noise-power", ">= 0"],
    );
    bad(
        &["noise", "--plant", &dip(), "--controller", &pdp, "--position-noise-power", "1e-9", "--rate", "0"],
        &["--rate"],
    );
    let manipulator = controller("manipulator-paper.toml");
    bad(
        &["noise", "--plant", &dip(), "--controller", &manipulator, "--position-noise-power", "1e-9"],
        &["manipulator-paper.toml"],
    );
    let unstable = scratch(
        "zero-gain.toml",
        "plant = \"dip-cart\"\ndof = 2\ninputs = 1\n[pdp]\ntau_s = 0.1\nposition_gain = [[0.0, 0.0]]\ndelayed_gain = [[0.0, 0.0]]\n",
    );
    bad(
        &["noise", "--plant", &dip(), "--controller", unstable.to_str().unwrap(), "--position-noise-power", "1e-9"],
        &["zero-gain.toml", "sampled loop is not stable"],
    );
}
