//! What the demo tables of docs/designer.md print ("What the demo prints:
//! §4.1 and §4.2"), each number to its printed digits, from the commands the
//! tables name; the demo's commands regenerate `controllers/*.toml` byte for
//! byte; and the sweep's zero crossing against the critical delay (two
//! independent algorithms: continuation with the argument principle, and the
//! rank-one factorization of Eqs. 37-42).

mod common;

use common::{json, num, plant};
use serde_json::Value;

fn repo(path: &str) -> String {
    format!("{}/../{path}", std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR"))
}

/// `value` as docs/designer.md prints it, with `decimals` decimals.
fn printed(value: f64, decimals: usize) -> String {
    format!("{value:.decimals$}")
}

fn row(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(num).collect()
}

fn assert_printed(what: &str, value: f64, decimals: usize, readme: &str) {
    let got = printed(value, decimals);
    println!("{what}: {value} prints as {got} (docs/designer.md: {readme})");
    assert_eq!(got, readme, "{what}");
}

#[test]
fn manipulator_rows_of_section_4_1() {
    // Eqs. (49)-(53): the paper's modal gains.
    let v = common::fully_with_the_papers_gains();
    let modes = v["modes"].as_array().expect("modes");
    assert_printed("modal stiffness 1", num(&modes[0]["stiffness"]), 4, "-23.7834");
    assert_printed("modal stiffness 2", num(&modes[1]["stiffness"]), 4, "-89.0607");
    let want_kp = [["-8.1821", "-3.4168"], ["-3.4168", "-6.8776"]];
    let want_kdp = [["3.3418", "1.3399"], ["1.3399", "2.7615"]];
    for i in 0..2 {
        let (kp, kdp) = (row(&v["kp"][i]), row(&v["kdp"][i]));
        for j in 0..2 {
            assert_printed(&format!("Kp[{i}][{j}]"), kp[j], 4, want_kp[i][j]);
            assert_printed(&format!("Kdp[{i}][{j}]"), kdp[j], 4, want_kdp[i][j]);
        }
    }
    assert_printed("abscissa (paper's gains)", num(&v["abscissa"]), 4, "-4.9095");
    // Beyond the paper: the fastest-decay gains, beside the published design.
    let v = json(&["fully", "--plant", &plant("manipulator.toml"), "--tau", "0.1", "--format", "json"]);
    assert_printed("abscissa (fastest decay)", num(&v["abscissa"]), 3, "-10.000");
    assert_printed("decay rate against the paper's", num(&v["abscissa"]) / num(&v["published"]["abscissa"]), 2, "2.04");
    // Fig. 3: the nonlinear manipulator under the paper's gains.
    let v = common::fig3_simulation(&repo("controllers/manipulator-paper.toml"));
    let last = num(&v[0]["final_deviation"]);
    println!("Fig. 3: final max|theta| {last:.1e} (docs/designer.md: 4.7e-13)");
    assert_eq!(format!("{last:.1e}"), "4.7e-13");
}

#[test]
fn pendulum_rows_of_section_4_2() {
    let dip = plant("dip-cart.toml");
    // Eqs. (57)-(64) with the paper's Kdp and delay.
    let v = json(&["under", "--plant", &dip, "--kdp", "13.4,-22.5", "--tau", "0.14", "--format", "json"]);
    let kp = row(&v["kp"][0]);
    assert_printed("Kp[0]", kp[0], 4, "41.0562");
    assert_printed("Kp[1]", kp[1], 4, "-32.4579");
    let omega = row(&v["omega"]);
    assert_printed("omega 1", omega[0], 4, "1.5112");
    assert_printed("omega 2", omega[1], 4, "10.6642");
    let first = &v["critical_delays"][0];
    assert_printed("first critical delay", num(&first["tau"]), 6, "0.198627");
    assert_printed("its frequency", num(&first["omega"]), 4, "15.8166");
    assert_eq!(first["direction"], "destabilizing");
    assert_printed("abscissa (paper's design)", num(&v["abscissa"]), 4, "-2.4445");
    // The delay choice, and Kdp and tau optimized together.
    let v = json(&["under", "--plant", &dip, "--tau", "auto", "--optimize", "--format", "json"]);
    assert_printed("best delay of the first stable interval", num(&v["best_delay"]["tau"]), 5, "0.14022");
    assert_printed("its abscissa", num(&v["best_delay"]["abscissa"]), 4, "-2.5581");
    assert_printed("rounded to the 1 kHz grid", num(&v["tau"]), 3, "0.140");
    let start = num(&v["abscissa"]);
    let o = &v["optimized"];
    let kdp = row(&o["kdp"][0]);
    assert_printed("optimized Kdp[0]", kdp[0], 2, "19.17");
    assert_printed("optimized Kdp[1]", kdp[1], 2, "-30.55");
    assert_printed("optimized tau", num(&o["tau"]), 3, "0.113");
    assert_printed("optimized abscissa", num(&o["abscissa"]), 3, "-2.809");
    assert_printed("its decay rate against the start's", num(&o["abscissa"]) / start, 2, "1.15");
    // Inside the cone of Eq. (36), better than its start, and re-optimized
    // on the tick grid (a whole number of 1 ms ticks).
    for s in v["sensitivity"].as_array().expect("sensitivity") {
        let c = row(&s["coeffs"]);
        let value: f64 = c.iter().zip(&kdp).map(|(a, b)| a * b).sum();
        assert!(value > 0.0, "Eq. (36) at omega {}: {value}", s["omega"]);
    }
    assert!(num(&o["abscissa"]) < start);
    let ticks = num(&o["tau"]) * 1000.0;
    assert!((ticks - ticks.round()).abs() < 1e-9, "{ticks} ticks");
    // The LQR baseline.
    let v = json(&["lqr", "--plant", &dip, "--format", "json"]);
    let k = row(&v["state_gain"][0]);
    for (got, want) in k.iter().zip(["75.9198", "-76.0213", "5.2324", "-11.6209"]) {
        assert_printed("K_sf", *got, 4, want);
    }
    assert_printed("LQR abscissa", num(&v["abscissa"]), 4, "-3.5051");
    // Fig. 6.
    let v = common::fig6_sweep();
    let curve = &v["curves"][0];
    assert!(num(&curve["abscissa"][0]).abs() < 1e-9, "0 at tau = 0");
    assert_printed("Fig. 6 minimum", num(&curve["min_abscissa"]), 4, "-2.4445");
    assert_printed("at the grid point", num(&curve["min_tau"]), 3, "0.140");
    assert_eq!(curve["zero_crossings"].as_array().expect("crossings").len(), 1);
    assert_printed("zero again at", num(&curve["zero_crossings"][0]), 5, "0.19863");
    // Fig. 7: the nonlinear pendulum under the paper's PDP and under LQR.
    let v = json(&[
        "simulate",
        "--plant",
        &dip,
        "--controller",
        &repo("controllers/dip-cart-pdp-paper.toml"),
        "--controller",
        &repo("controllers/dip-cart-lqr.toml"),
        "--initial",
        "0.05,0.05",
        "--duration",
        "10",
        "--format",
        "json",
    ]);
    let (pdp, lqr) = (num(&v[0]["final_deviation"]), num(&v[1]["final_deviation"]));
    println!("Fig. 7: final max|theta| {pdp:.0e} and {lqr:.0e} (docs/designer.md: 4e-11 and 2e-16)");
    assert_eq!((format!("{pdp:.0e}"), format!("{lqr:.0e}")), ("4e-11".to_owned(), "2e-16".to_owned()));
}

#[test]
fn the_sweeps_zero_crossing_is_the_critical_delay() {
    let dip = plant("dip-cart.toml");
    let sweep = common::fig6_sweep();
    let crossing = num(&sweep["curves"][0]["zero_crossings"][0]);
    let design = json(&["under", "--plant", &dip, "--kdp", "13.4,-22.5", "--tau", "0.14", "--format", "json"]);
    let critical = num(&design["critical_delays"][0]["tau"]);
    println!("zero crossing of the sweep {crossing:.12}, first critical delay {critical:.12}");
    assert!((crossing - critical).abs() < 1e-6, "{crossing} vs {critical}");
}

/// The demo's commands that write controller files (scripts/demo.sh), with
/// the file each writes.
const WRITERS: [(&str, &str); 14] = [
    ("lqr --plant plants/chain-50.toml", "chain-50-lqr.toml"),
    ("lqr --plant plants/chain-100.toml", "chain-100-lqr.toml"),
    ("fully --plant plants/shear-building-20.toml --tau 0.01", "shear-building-20-pdp.toml"),
    (
        "fully --plant plants/manipulator.toml --tau 0.1 --modal-kp=-200,-240 --modal-kdp=80,100",
        "manipulator-paper.toml",
    ),
    ("fully --plant plants/manipulator.toml --tau 0.1", "manipulator-fastest.toml"),
    ("under --plant plants/dip-cart.toml --kdp 13.4,-22.5 --tau 0.14", "dip-cart-pdp-paper.toml"),
    ("under --plant plants/dip-cart.toml --tau auto --optimize", "dip-cart-pdp-optimized.toml"),
    ("lqr --plant plants/dip-cart.toml", "dip-cart-lqr.toml"),
    (
        "under --plant plants/dip-cart.toml --kdp 13.4,-22.5 --tau 0.14 --optimize noise --decay-margin 1",
        "dip-cart-pdp-noise.toml",
    ),
    (
        "lqr --plant plants/dip-cart.toml --estimator filtered --timing-model timing/this-machine.toml",
        "dip-cart-lqr-filtered.toml",
    ),
    (
        "lqr --plant plants/dip-cart.toml --estimator kalman --timing-model timing/this-machine.toml",
        "dip-cart-lqg.toml",
    ),
    ("lqr --plant plants/manipulator.toml", "manipulator-lqr.toml"),
    (
        "lqr --plant plants/manipulator.toml --estimator filtered --timing-model timing/this-machine.toml",
        "manipulator-lqr-filtered.toml",
    ),
    (
        "lqr --plant plants/manipulator.toml --estimator kalman --timing-model timing/this-machine.toml",
        "manipulator-lqg.toml",
    ),
];

#[test]
fn demo_commands_regenerate_the_controller_files_byte_for_byte() {
    let demo = std::fs::read_to_string(repo("scripts/demo.sh")).expect("scripts/demo.sh");
    let demo = demo.replace("\\\n", " ");
    let dir = std::env::temp_dir().join(format!("pdp-design-regenerate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    for (command, file) in WRITERS {
        // The demo runs this very command (its flags may wrap across lines).
        let line = format!("\"$PDP\" {command} --out controllers/{file}");
        let squeezed = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(squeezed(&demo).contains(&squeezed(&line)), "scripts/demo.sh no longer runs `{line}`");
        let out = dir.join(file);
        let mut args: Vec<String> = command
            .split(' ')
            .map(|a| a.replace("plants/", &repo("plants/")).replace("timing/", &repo("timing/")))
            .collect();
        args.extend(["--out".to_owned(), out.display().to_string()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = common::run(&args);
        assert!(run.status.success(), "{command}: {}", String::from_utf8_lossy(&run.stderr));
        let (made, kept) = (std::fs::read(&out).expect("written"), std::fs::read(repo(&format!("controllers/{file}"))));
        assert_eq!(
            String::from_utf8_lossy(&made),
            String::from_utf8_lossy(&kept.expect("controller file")),
            "{command} does not regenerate controllers/{file}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
