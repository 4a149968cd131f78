//! `pdp-design` on the sampled loop the stack runs: `sampled` (spectral
//! radius and decay rate against the decay of the loop simulated through
//! the real law, the lowest stable rate), `noise` with a timing, `lqr` with
//! the position-only estimators, `under --optimize noise`, `roots` of an
//! estimator's loop, and every bad input of them (status 2, one line).

mod common;

use common::{bad, json, num, plant, run};
use designer::under::step1::first_order_plant;
use nalgebra::{DMatrix, DVector};
use wire::ControllerFile;
use wire::law::{ControlLaw, DelayRounding};

fn controller(name: &str) -> String {
    format!(
        "{}/../controllers/{name}",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    )
}

fn scratch(name: &str, text: &str) -> String {
    common::scratch("cli-sampled", name, text).display().to_string()
}

/// The decay rate of the paper's PDP loop at 1 kHz from its simulation
/// through the stack's own law on the exactly discretized linear plant:
/// the slope of ln |x_k| between 20 s and 40 s, where the dominant pair
/// alone is left. A second method beside the eigenvalues of the lifted loop.
fn simulated_decay_rate() -> f64 {
    let file = ControllerFile::load(std::path::Path::new(&controller("dip-cart-pdp-paper.toml"))).expect("file");
    let linear =
        models::Plant::from_file(&wire::PlantFile::load(std::path::Path::new(&plant("dip-cart.toml"))).expect("plant"))
            .linearize();
    let (a, b) = first_order_plant(&linear).expect("M invertible");
    let h = 1e-3;
    let mut block = DMatrix::zeros(5, 5);
    block.view_mut((0, 0), (4, 4)).copy_from(&a);
    block.view_mut((0, 4), (4, 1)).copy_from(&b);
    let e = (block * h).exp();
    let (phi, gamma) = (e.view((0, 0), (4, 4)).into_owned(), e.view((0, 4), (4, 1)).into_owned());
    let mut law = ControlLaw::new(&file, 1000.0, DelayRounding::Refuse).expect("law");
    let mut x = DVector::from_column_slice(&[0.05, 0.05, 0.0, 0.0]);
    let mut u = [0.0];
    let log_norm = |k: usize, x: &DVector<f64>| (k as f64 * h, x.norm().ln());
    let (mut early, mut late) = ((0.0, 0.0), (0.0, 0.0));
    for k in 0..=40_000 {
        if k == 20_000 {
            early = log_norm(k, &x);
        }
        if k == 40_000 {
            late = log_norm(k, &x);
        }
        law.command(&[x[0], x[1]], &[x[2], x[3]], &mut u);
        x = &phi * &x + &gamma * u[0];
    }
    (late.1 - early.1) / (late.0 - early.0)
}

#[test]
fn sampled_pdp_decays_as_its_simulation_and_beside_the_delay_equation() {
    let v = json(&[
        "sampled",
        "--plant",
        &plant("dip-cart.toml"),
        "--controller",
        &controller("dip-cart-pdp-paper.toml"),
        "--rate",
        "1000",
        "--format",
        "json",
    ]);
    let (radius, decay, abscissa) =
        (num(&v[0]["spectral_radius"]), num(&v[0]["decay_rate"]), num(&v[0]["continuous_abscissa"]));
    let simulated = simulated_decay_rate();
    println!(
        "sampled PDP at 1 kHz: radius {radius:.9}, ln(rho) * rate {decay:.5} 1/s, simulated {simulated:.5}, the delay equation's abscissa {abscissa:.4}"
    );
    assert!((decay / simulated - 1.0).abs() < 0.01, "{decay} vs {simulated}");
    // The hold acts like half a tick more of delay, which moves the paper's
    // design towards the best delay of Fig. 6 (0.14022 s, -2.5581): faster.
    assert!((abscissa + 2.4445).abs() < 5e-5 && decay < abscissa && decay > -2.5581, "{decay} beside {abscissa}");
    assert_eq!(v[0]["states"], 4 + 140 + 1);
}

#[test]
fn the_lowest_stable_rate_is_stable_and_the_next_one_down_is_not() {
    let v = json(&[
        "sampled",
        "--plant",
        &plant("dip-cart.toml"),
        "--controller",
        &controller("dip-cart-pdp-paper.toml"),
        "--rate",
        "1000",
        "--min-rate",
        "--format",
        "json",
    ]);
    let (lowest, below) = (num(&v[0]["min_rate_hz"]), num(&v[0]["unstable_below_hz"]));
    println!("PDP: stable down to {lowest} Hz, unstable at {below} Hz");
    // Rates keep tau = 0.14 s whole: N / 0.14 Hz.
    assert!((lowest * 0.14 - (lowest * 0.14).round()).abs() < 1e-9 && below < lowest, "{lowest} {below}");
    let at = |r: f64| {
        json(&[
            "sampled",
            "--plant",
            &plant("dip-cart.toml"),
            "--controller",
            &controller("dip-cart-pdp-paper.toml"),
            "--rate",
            &r.to_string(),
            "--format",
            "json",
        ])
    };
    assert!(num(&at(lowest)[0]["spectral_radius"]) < 1.0);
    bad(
        &[
            "sampled",
            "--plant",
            &plant("dip-cart.toml"),
            "--controller",
            &controller("dip-cart-pdp-paper.toml"),
            "--rate",
            &below.to_string(),
        ],
        &["the sampled loop is unstable", "it is stable from"],
    );
    let lqr = json(&[
        "sampled",
        "--plant",
        &plant("dip-cart.toml"),
        "--controller",
        &controller("dip-cart-lqr.toml"),
        "--min-rate",
        "--format",
        "json",
    ]);
    let (lowest, below) = (num(&lqr[0]["min_rate_hz"]), num(&lqr[0]["unstable_below_hz"]));
    assert!(below < lowest && lowest - below < 1e-3 * lowest, "bisected: {lowest} {below}");
}

#[test]
fn misses_raise_the_prediction_of_the_differenced_lqr_far_more_than_pdps() {
    let predict = |p: &str| {
        json(&[
            "noise",
            "--plant",
            &plant("dip-cart.toml"),
            "--controller",
            &controller("dip-cart-pdp-paper.toml"),
            "--controller",
            &controller("dip-cart-lqr.toml"),
            "--velocity",
            "difference",
            "--position-noise-power",
            "1e-10",
            "--miss-probability",
            p,
            "--format",
            "json",
        ])
    };
    let (ideal, missing) = (predict("0"), predict("1e-3"));
    let ratio = |k: usize| num(&missing[k]["position_rms"][0]) / num(&ideal[k]["position_rms"][0]);
    println!("at 1e-3 of commands missed, theta1 rms times: PDP {:.3}, differenced LQR {:.2}", ratio(0), ratio(1));
    assert!(ratio(0) < 1.01 && ratio(1) > 5.0, "{} {}", ratio(0), ratio(1));
    assert_eq!(missing[1]["velocity"], "difference");
}

#[test]
fn position_only_estimators_are_designed_tuned_and_analysed() {
    let dir = std::env::temp_dir().join(format!("pdp-design-cli-sampled-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    for (estimator, knob, name) in
        [("filtered", "filter_time_constant_s", "f.toml"), ("kalman", "process_noise_power", "k.toml")]
    {
        let out = dir.join(name);
        let v = json(&[
            "lqr",
            "--plant",
            &plant("dip-cart.toml"),
            "--estimator",
            estimator,
            "--miss-probability",
            "1e-3",
            "--out",
            &out.display().to_string(),
            "--format",
            "json",
        ]);
        let e = &v["estimator"];
        assert_eq!(
            (e["kind"].as_str(), e["knob"].as_str(), e["tuned"].as_bool()),
            (Some(estimator), Some(knob), Some(true))
        );
        assert!(num(&e["spectral_radius"]) < 1.0 && num(&e["value"]) > 0.0, "{e}");
        // The file reads back, and its loop is analysed as sampled.
        let roots = json(&[
            "roots",
            "--plant",
            &plant("dip-cart.toml"),
            "--controller",
            &out.display().to_string(),
            "--format",
            "json",
        ]);
        assert!((num(&roots["spectral_radius"]) - num(&e["spectral_radius"])).abs() < 1e-12, "{roots}");
        let noise = json(&[
            "noise",
            "--plant",
            &plant("dip-cart.toml"),
            "--controller",
            &out.display().to_string(),
            "--position-noise-power",
            "1e-10",
            "--miss-probability",
            "1e-3",
            "--format",
            "json",
        ]);
        let predicted = num(&noise[0]["position_rms"][0]);
        assert!((predicted / num(&e["predicted_position_rms"][0]) - 1.0).abs() < 1e-9, "{predicted} {e}");
        // A filter tuned for misses beats the plain difference under them.
        if estimator == "filtered" {
            let diff = json(&[
                "noise",
                "--plant",
                &plant("dip-cart.toml"),
                "--controller",
                &controller("dip-cart-lqr.toml"),
                "--velocity",
                "difference",
                "--position-noise-power",
                "1e-10",
                "--miss-probability",
                "1e-3",
                "--format",
                "json",
            ]);
            assert!(predicted < num(&diff[0]["position_rms"][0]) / 2.0, "{predicted} {diff}");
        }
    }
    let kalman = dir.join("k.toml").display().to_string();
    bad(
        &["roots", "--plant", &plant("dip-cart.toml"), "--controller", &kalman, "--rate", "500"],
        &["designed for 1000 Hz, not 500 Hz"],
    );
    bad(
        &["sampled", "--plant", &plant("dip-cart.toml"), "--controller", &kalman, "--min-rate"],
        &["designed for one rate"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_pdp_designed_for_noise_beats_the_papers_within_its_decay_margin() {
    let v = json(&[
        "under",
        "--plant",
        &plant("dip-cart.toml"),
        "--kdp",
        "13.4,-22.5",
        "--tau",
        "0.14",
        "--optimize",
        "noise",
        "--decay-margin",
        "1",
        "--format",
        "json",
    ]);
    let o = &v["noise_optimized"];
    let (theirs, ours) = (num(&o["design_position_rms"][0]), num(&o["predicted_position_rms"][0]));
    println!(
        "noise-optimal PDP: tau {} s, abscissa {:.4}: theta1 rms {ours:.4e} (the paper's {theirs:.4e})",
        num(&o["tau"]),
        num(&o["abscissa"])
    );
    assert!(ours < theirs && num(&o["abscissa"]) <= -1.0 + 1e-9, "{o}");
    let tau_ticks = num(&o["tau"]) * 1000.0;
    assert!((tau_ticks - tau_ticks.round()).abs() < 1e-9, "whole ticks: {tau_ticks}");
    bad(
        &[
            "under",
            "--plant",
            &plant("dip-cart.toml"),
            "--kdp",
            "13.4,-22.5",
            "--tau",
            "0.14",
            "--optimize",
            "noise",
            "--decay-margin",
            "5",
        ],
        &["--decay-margin 5", "does not meet it"],
    );
}

#[test]
fn bad_timings_rates_and_knobs_are_refused() {
    let dip = plant("dip-cart.toml");
    let pdp = controller("dip-cart-pdp-paper.toml");
    bad(
        &["sampled", "--plant", &dip, "--controller", &pdp, "--latency", "0.001"],
        &["--latency 0.001", "misses its tick"],
    );
    bad(
        &["noise", "--plant", &dip, "--controller", &pdp, "--position-noise-power", "1e-10", "--latency", "0.002"],
        &["--latency 0.002"],
    );
    bad(
        &["noise", "--plant", &dip, "--controller", &pdp, "--position-noise-power", "1e-10", "--miss-probability", "1"],
        &["--miss-probability 1: must be below 1"],
    );
    bad(
        &["noise", "--plant", &dip, "--controller", &pdp, "--position-noise-power", "1e-10", "--sample-time", "0.002"],
        &["--sample-time 0.002", "--method frequency"],
    );
    let negative = scratch("negative.toml", "[latency_us]\nconstant = -5.0\n");
    bad(
        &[
            "noise",
            "--plant",
            &dip,
            "--controller",
            &pdp,
            "--position-noise-power",
            "1e-10",
            "--timing-model",
            &negative,
        ],
        &["negative.toml: latency_us: constant -5"],
    );
    let above = scratch(
        "above.toml",
        "[latency_us]\nconstant = 5.0\n[misses]\nprobability = 1.5\nlate_by_us = { constant = 1.0 }\n",
    );
    bad(
        &["noise", "--plant", &dip, "--controller", &pdp, "--position-noise-power", "1e-10", "--timing-model", &above],
        &["above.toml: misses.probability: 1.5"],
    );
    bad(
        &["noise", "--plant", &dip, "--controller", &pdp, "--position-noise-power", "1e-10", "--timing-scale", "2"],
        &["--timing-scale: only with --timing-model"],
    );
    bad(
        &["lqr", "--plant", &dip, "--filter-time-constant", "0.01"],
        &["--filter-time-constant: only with --estimator filtered"],
    );
    bad(
        &["lqr", "--plant", &dip, "--estimator", "filtered", "--process-noise-power", "1"],
        &["--process-noise-power: only with --estimator kalman"],
    );
    // A delay line of 3000 ticks: 3000 loops of up to 3005 states, beyond the search's budget.
    let long = scratch(
        "long.toml",
        "plant = \"dip-cart\"\ndof = 2\ninputs = 1\n[pdp]\ntau_s = 3.0\nposition_gain = [[54.46, -54.96]]\ndelayed_gain = [[-13.4, 22.5]]\n",
    );
    bad(&["sampled", "--plant", &dip, "--controller", &long, "--min-rate"], &["--min-rate", "beyond its budget"]);
    let out = run(&["sampled", "--plant", &dip, "--controller", &pdp, "--rate", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn pareto_draws_the_families_and_the_files() {
    let dir = std::env::temp_dir().join(format!("pdp-design-pareto-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    let svg = dir.join("pareto.svg");
    let v = json(&[
        "pareto",
        "--plant",
        &plant("dip-cart.toml"),
        "--margins",
        "1",
        "--controller",
        &controller("dip-cart-pdp-paper.toml"),
        "--out",
        &svg.display().to_string(),
        "--format",
        "json",
    ]);
    let names: Vec<&str> = v.as_array().expect("families").iter().filter_map(|f| f["name"].as_str()).collect();
    assert_eq!(
        names,
        ["PDP, noise-optimal", "LQR, filtered derivative", "LQG", "dip-cart-pdp-paper", "LQR, differenced"]
    );
    let pdp = &v[0]["points"][0];
    assert!((num(&pdp["decay_rate"]) - 1.0).abs() < 0.05, "the margin binds: {pdp}");
    let paper = &v[3]["points"][0];
    assert!((num(&paper["decay_rate"]) - 2.4992).abs() < 1e-3, "{paper}");
    assert!(std::fs::read_to_string(&svg).expect("svg").contains("<svg") && dir.join("pareto.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}
