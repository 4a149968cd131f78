//! `pdp-design` end to end: the acceptance figures of §4.1 and every kind of
//! bad input (exit status 2, one line naming the file or flag and the field).

mod common;

use std::path::Path;

use common::{bad, json, plant, run};
use serde_json::Value;

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("rows")
        .iter()
        .map(|r| r.as_array().expect("row").iter().map(|x| x.as_f64().expect("number")).collect())
        .collect()
}

fn scratch(name: &str, text: &str) -> std::path::PathBuf {
    common::scratch("cli", name, text)
}

#[test]
fn linearize_manipulator_gives_eq48() {
    let v = json(&["linearize", "--plant", &plant("manipulator.toml"), "--format", "json"]);
    let (m, k, b) = (matrix(&v["mass"]), matrix(&v["stiffness"]), matrix(&v["input"]));
    println!("M = {m:?} (Eq. 48: [[0.03746269, 0.01842656], [0.01842656, 0.03386502]])");
    println!("K = {k:?} (Eq. 48: diag(-2.0162373, -0.9761094))");
    let want_m = [[0.03746269, 0.01842656], [0.01842656, 0.03386502]];
    let want_k = [[-2.0162373, 0.0], [0.0, -0.9761094]];
    for i in 0..2 {
        for j in 0..2 {
            // Half a unit of the last printed digit (0.018426555 prints as 0.01842656).
            assert!((m[i][j] - want_m[i][j]).abs() <= 5.000001e-9, "M[{i}][{j}]");
            assert!((k[i][j] - want_k[i][j]).abs() <= 5.000001e-8, "K[{i}][{j}]");
            assert!((b[i][j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15);
        }
    }
}

#[test]
fn linearize_dip_cart_gives_eq56() {
    let v = json(&["linearize", "--plant", &plant("dip-cart.toml"), "--format", "json"]);
    let m = nalgebra::DMatrix::from_row_iterator(2, 2, matrix(&v["mass"]).concat());
    let k = nalgebra::DMatrix::from_row_iterator(2, 2, matrix(&v["stiffness"]).concat());
    let b = nalgebra::DMatrix::from_row_iterator(2, 1, matrix(&v["input"]).concat());
    let inv = m.try_inverse().expect("M invertible");
    let (kt, bt) = (&inv * k, &inv * b);
    println!("M^-1 K = {kt:.8}M^-1 B = {bt:.8}");
    let want_k = [[-73.48748611, 19.35811443], [39.98583803, -39.35662109]];
    let want_b = [5.52340527, -0.06420581];
    for i in 0..2 {
        for j in 0..2 {
            // The printed digits are rounded to 8 decimals: 1e-8 relative or half a unit.
            assert!((kt[(i, j)] - want_k[i][j]).abs() <= 1e-8 * want_k[i][j].abs() + 5e-9);
        }
        assert!((bt[(i, 0)] - want_b[i]).abs() <= 1e-8 * want_b[i].abs() + 5e-9);
    }
}

#[test]
fn fully_with_the_papers_gains_gives_eq53() {
    let v = common::fully_with_the_papers_gains();
    let modes = v["modes"].as_array().expect("modes");
    let k: Vec<f64> = modes.iter().map(|m| m["stiffness"].as_f64().expect("k")).collect();
    assert!((k[0] + 23.7834).abs() < 5e-4 && (k[1] + 89.0607).abs() < 5e-4, "{k:?}");
    assert!(modes.iter().all(|m| m["stable"] == Value::Bool(true)));
    let want_kp = [[-8.1821, -3.4168], [-3.4168, -6.8776]];
    let want_kdp = [[3.3418, 1.3399], [1.3399, 2.7615]];
    let (kp, kdp) = (matrix(&v["kp"]), matrix(&v["kdp"]));
    for i in 0..2 {
        for j in 0..2 {
            assert!((kp[i][j] - want_kp[i][j]).abs() < 5e-4 && (kdp[i][j] - want_kdp[i][j]).abs() < 5e-4);
        }
    }
    assert!(v["abscissa"].as_f64().expect("abscissa") < 0.0);
    assert_eq!(matrix(&v["modal_matrix"]).len(), 2);
}

#[test]
fn fully_without_gains_beats_the_published_design_and_writes_a_controller() {
    let out = scratch("fully-auto.toml", "");
    let v = json(&[
        "fully",
        "--plant",
        &plant("manipulator.toml"),
        "--tau",
        "0.1",
        "--format",
        "json",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    let ours = v["abscissa"].as_f64().expect("abscissa");
    let paper = v["published"]["abscissa"].as_f64().expect("published abscissa");
    println!("abscissa: automatic {ours}, published {paper}");
    assert!(ours <= 1.5 * paper);
    let c = wire::ControllerFile::load(&out).expect("controller file");
    c.check_fits(&out, 2, 2).expect("fits the manipulator");
    assert_eq!(c.pdp.expect("pdp").tau_s, 0.1);
}

#[test]
fn mode_reports_roots_and_lemma1() {
    let v = json(&["mode", "--stiffness=-23.7834", "--kp=-200", "--kdp", "80", "--tau", "0.1", "--format", "json"]);
    assert_eq!(v["unstable_roots"], 0);
    assert_eq!(v["lemma1_stable"], Value::Bool(true));
    let roots = v["roots"].as_array().expect("roots");
    let first = roots[0]["re"].as_f64().expect("re");
    assert!((first - v["abscissa"].as_f64().expect("abscissa")).abs() < 1e-12);
    assert!(roots.windows(2).all(|w| w[0]["re"].as_f64() >= w[1]["re"].as_f64()), "rightmost first");
    let v = json(&["mode", "--stiffness", "6", "--kp", "0", "--kdp", "3", "--tau", "1.1", "--format", "json"]);
    assert_eq!(v["unstable_roots"], 2, "past tau = pi/3 (O3)");
    let v = json(&[
        "mode",
        "--stiffness",
        "6",
        "--damping",
        "0.5",
        "--kp",
        "0",
        "--kdp",
        "3",
        "--tau",
        "1.1",
        "--format",
        "json",
    ]);
    assert_eq!(v["lemma1_stable"], Value::Null, "Lemma 1 is for undamped modes");
}

#[test]
fn chart_writes_svg_and_json() {
    let out = scratch("chart.svg", "");
    let v = json(&[
        "chart",
        "--stiffness=-23.7834",
        "--tau",
        "0.1",
        "--resolution",
        "12",
        "--out",
        out.to_str().expect("utf-8"),
        "--format",
        "json",
    ]);
    assert_eq!(v["grid"], 144);
    let svg = std::fs::read_to_string(&out).expect("svg");
    assert!(svg.contains("<svg") && svg.contains("kdp"));
    let grid: Value =
        serde_json::from_str(&std::fs::read_to_string(out.with_extension("json")).expect("json")).expect("grid");
    assert_eq!(grid["counts"].as_array().expect("counts").len(), 12);
    assert!(!grid["lines"].as_array().expect("lines").is_empty(), "Eq. (10) lines");
}

const LINEAR: &str = "[linear]\nmass = [[2.0, 0.0], [0.0, 1.0]]\nstiffness = [[-1.0, 0.5], [0.5, -2.0]]\ninput = [[1.0, 0.0], [0.0, 1.0]]\n";

/// A scratch plant file of the bad-input test, in a folder of its own (the
/// test removes it while the other tests still write theirs).
fn linear_with(name: &str, from: &str, to: &str) -> String {
    let path = common::scratch("cli-bad", name, &LINEAR.replace(from, to));
    path.to_str().expect("utf-8").to_owned()
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let base = linear_with("good.toml", "", "");
    assert!(run(&["fully", "--plant", &base, "--tau", "0.1"]).status.success(), "the base file is good");
    let cases: Vec<(String, Vec<&str>)> = vec![
        (linear_with("malformed.toml", "mass = [[2.0", "mass = [[2.0,,"), vec!["malformed.toml", "line 2"]),
        (
            linear_with("missing.toml", "input = [[1.0, 0.0], [0.0, 1.0]]\n", ""),
            vec!["missing.toml", "missing field `input`"],
        ),
        (
            linear_with("sizes.toml", "input = [[1.0, 0.0], [0.0, 1.0]]", "input = [[1.0, 0.0]]"),
            vec!["sizes.toml", "linear.input", "rows"],
        ),
        (linear_with("asym.toml", "[0.5, -2.0]", "[0.7, -2.0]"), vec!["asym.toml", "linear.stiffness", "symmetric"]),
        (
            linear_with("notpd.toml", "[[2.0, 0.0]", "[[-2.0, 0.0]"),
            vec!["notpd.toml", "linear.mass", "positive definite"],
        ),
        (
            linear_with("rank.toml", "input = [[1.0, 0.0], [0.0, 1.0]]", "input = [[1.0, 0.0], [2.0, 0.0]]"),
            vec!["rank.toml", "linear.input", "rank 1 < 2"],
        ),
        (linear_with("nan.toml", "[[2.0, 0.0]", "[[nan, 0.0]"), vec!["nan.toml", "linear.mass", "not a finite number"]),
        (linear_with("typo.toml", "stiffness", "stifness"), vec!["typo.toml", "stifness"]),
    ];
    for (file, wants) in &cases {
        bad(&["fully", "--plant", file, "--tau", "0.1"], wants);
    }
    bad(&["fully", "--plant", "no/such/plant.toml", "--tau", "0.1"], &["no/such/plant.toml", "cannot read"]);
    bad(&["fully", "--plant", &base, "--tau", "0"], &["--tau", "must be > 0"]);
    bad(&["fully", "--plant", &base, "--tau=-0.1"], &["--tau", "must be > 0"]);
    bad(&["fully", "--plant", &base, "--tau", "nan"], &["--tau", "not a finite number"]);
    bad(&["fully", "--plant", &base, "--tau", "0.1", "--modal-kp=1", "--modal-kdp=1"], &["--modal-kp", "2 modes"]);
    bad(&["fully", "--plant", &base, "--tau", "0.1", "--modal-kp=1,2"], &["--modal-kdp"]);
    bad(&["mode", "--stiffness", "1", "--kp", "0", "--kdp", "inf", "--tau", "0.1"], &["--kdp", "not a finite number"]);
    bad(
        &["mode", "--mass", "0", "--stiffness", "1", "--kp", "0", "--kdp", "1", "--tau", "0.1"],
        &["--mass", "must be > 0"],
    );
    bad(
        &["chart", "--stiffness", "1", "--tau", "0.1", "--kp-range", "3:1", "--out", "x.svg"],
        &["--kp-range", "A < B"],
    );
    bad(&["chart", "--stiffness", "1", "--tau", "0.1", "--out", "x.png"], &["--out", ".svg"]);
    bad(&["linearize"], &["--plant"]);
    let _ = std::fs::remove_dir_all(Path::new(&base).parent().expect("dir"));
}

#[test]
fn simulate_checks_fig3_and_refuses_a_fractional_delay() {
    let controller = format!(
        "{}/../controllers/manipulator-paper.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    );
    let v = common::fig3_simulation(&controller);
    let last = v[0]["final_deviation"].as_f64().expect("final deviation");
    println!("final max|theta| after 5 s: {last} (Fig. 3: < 1e-3)");
    assert!(last < 1e-3);
    assert_eq!(v[0]["samples"], 5001);
    // 0.1 s is 33.3 ticks at 333 Hz: the delay line cannot hold it exactly.
    bad(
        &[
            "simulate",
            "--plant",
            &plant("manipulator.toml"),
            "--controller",
            &controller,
            "--initial",
            "0.1,-0.1",
            "--rate",
            "333",
        ],
        &["manipulator-paper.toml", "not a whole number of ticks"],
    );
    bad(
        &["simulate", "--plant", &plant("manipulator.toml"), "--controller", &controller, "--initial", "0.1"],
        &["--initial", "2 coordinates"],
    );
}
