//! The large plants of issue 15 (plants/chain-N.toml, a chain of N unit
//! masses and springs with one force at its free end; plants/
//! shear-building-20.toml, a 20-storey shear frame with an actuator in every
//! storey) against the formulas they are written from
//! (plants/make_structures.py), and `pdp-design` on them end to end.
//! (The 50-mass chain's commands take seconds to a minute: they are timed
//! in docs/designer-performance.md, not here.)

mod common;

use std::path::Path;

use common::{json, num, plant};
use models::LinearPlant;
use nalgebra::DMatrix;

fn linear(name: &str) -> LinearPlant {
    let file = wire::PlantFile::load(Path::new(&plant(name))).expect("plant file");
    models::Plant::try_from_file(&file).expect("plant").linearize()
}

/// K of a shear frame (or chain) with storey stiffnesses `k` (storey 1 on the ground).
fn shear_stiffness(k: &[f64]) -> DMatrix<f64> {
    let n = k.len();
    DMatrix::from_fn(n, n, |i, j| match (i, j) {
        _ if i == j => k[i] + k.get(i + 1).copied().unwrap_or(0.0),
        _ if j == i + 1 => -k[j],
        _ if i == j + 1 => -k[i],
        _ => 0.0,
    })
}

#[test]
fn the_plant_files_are_the_structures_they_name() {
    for n in [10, 25, 50, 100, 200] {
        let p = linear(&format!("chain-{n}.toml"));
        assert_eq!(p.mass, DMatrix::identity(n, n), "chain-{n}: M = I");
        assert_eq!(p.stiffness, shear_stiffness(&vec![1.0; n]), "chain-{n}: K");
        assert_eq!(p.damping, DMatrix::zeros(n, n));
        let mut b = DMatrix::zeros(n, 1);
        b[(n - 1, 0)] = 1.0;
        assert_eq!(p.input, b, "chain-{n}: the force on the free mass");
    }
    let p = linear("shear-building-20.toml");
    let masses: Vec<f64> = (0..20).map(|i| 1.2 - 0.4 * i as f64 / 19.0).collect();
    let storeys: Vec<f64> = (0..20).map(|i| 1800.0 - 800.0 * i as f64 / 19.0).collect();
    let close = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() <= 1e-12 * b.amax();
    assert!(close(&p.mass, &DMatrix::from_diagonal(&nalgebra::DVector::from_vec(masses))));
    assert!(close(&p.stiffness, &shear_stiffness(&storeys)));
    // An actuator in storey j pushes floor j up and floor j - 1 down.
    let b = DMatrix::from_fn(20, 20, |i, j| {
        if i == j {
            1.0
        } else if j == i + 1 {
            -1.0
        } else {
            0.0
        }
    });
    assert_eq!(p.input, b);
}

#[test]
fn fully_on_the_building_places_a_triple_root_per_mode() {
    // §3.1 with the fastest-decay gains: every mode gets a triple root at
    // -1/tau (oracle O5a), so the coupled 20-DOF loop has one root of
    // multiplicity 60 there.
    let out = common::scratch("structures", "building.toml", "");
    let building = plant("shear-building-20.toml");
    let v = json(&[
        "fully",
        "--plant",
        &building,
        "--tau",
        "0.05",
        "--out",
        out.to_str().expect("utf-8"),
        "--format",
        "json",
    ]);
    println!("abscissa {} (closed form -1/tau = -20)", v["abscissa"]);
    assert!((num(&v["abscissa"]) + 20.0).abs() < 1e-9);
    assert!(v["modes"].as_array().expect("modes").iter().all(|m| m["stable"] == true));
    let r = json(&["roots", "--plant", &building, "--controller", out.to_str().expect("utf-8"), "--format", "json"]);
    let first = &r["roots"][0];
    println!("rightmost root {} + {}i, multiplicity {}", first["re"], first["im"], first["multiplicity"]);
    assert_eq!(first["multiplicity"], 60);
    assert!((num(&first["re"]) + 20.0).abs() < 1e-9 && num(&first["im"]) == 0.0);
    let lqr = json(&["lqr", "--plant", &building, "--format", "json"]);
    assert!(num(&lqr["abscissa"]) < 0.0);
}

#[test]
fn under_on_the_chains_gives_the_delays_and_abscissae_of_before() {
    // The numbers the designer gave before issue 15 (issue 15: tau 0.018 s,
    // abscissa -0.011461 for 10 masses; 0.003 s, -0.001862 for 25), in
    // 27 s and 557 s.
    for (n, tau, abscissa) in [(10, "0.018", "-0.011461"), (25, "0.003", "-0.001862")] {
        let v = json(&["under", "--plant", &plant(&format!("chain-{n}.toml")), "--tau", "auto", "--format", "json"]);
        println!("chain-{n}: tau {} s, abscissa {}", v["tau"], v["abscissa"]);
        assert_eq!(format!("{:.3}", num(&v["tau"])), tau);
        assert_eq!(format!("{:.6}", num(&v["abscissa"])), abscissa);
    }
}

#[test]
fn the_buildings_sweep_crosses_zero_at_its_critical_delay() {
    // Several inputs: the critical delays come from the phase sweep here,
    // the zero crossing from continuation and the argument principle.
    let building = plant("shear-building-20.toml");
    let design = json(&["under", "--plant", &building, "--tau", "auto", "--format", "json"]);
    let critical = num(&design["critical_delays"][0]["tau"]);
    let kdp: Vec<String> = design["kdp"]
        .as_array()
        .expect("rows")
        .iter()
        .flat_map(|r| r.as_array().expect("row").iter().map(|x| num(x).to_string()))
        .collect();
    let kdp = format!("--kdp={}", kdp.join(","));
    let sweep = json(&["sweep", "--plant", &building, &kdp, "--tau-max", "0.05", "--points", "51", "--format", "json"]);
    let crossing = num(&sweep["curves"][0]["zero_crossings"][0]);
    println!("zero crossing {crossing:.12}, first critical delay {critical:.12}");
    assert!((crossing - critical).abs() < 1e-6);
}
