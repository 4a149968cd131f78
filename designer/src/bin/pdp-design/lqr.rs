//! `pdp-design lqr`: the LQR baseline `u = -K_sf [q; q']` (Eq. 57).

use designer::care::lqr;
use designer::closed_loop::DelayedSecondOrder;
use designer::spectrum::{SpectrumOptions, rightmost};
use designer::under::step1::first_order_plant;
use serde::Serialize;
use wire::{ControllerFile, LqrLaw};

use crate::args::{Format, LqrArgs};
use crate::error::CliError;
use crate::inputs::{load_plant, write_file};
use crate::output::{informative, print_json, rows};
use crate::weights::weights;

#[derive(Serialize)]
struct Json {
    plant: String,
    state_gain: Vec<Vec<f64>>,
    closed_loop: Vec<(f64, f64)>,
    abscissa: f64,
    controller_file: Option<String>,
}

pub fn run(args: &LqrArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    let (q, r) = weights(&args.weights, n, m)?;
    let (a, b) = first_order_plant(&loaded.linear)
        .ok_or_else(|| CliError::input(format!("{}: singular mass matrix", args.plant.display())))?;
    let care =
        lqr(&a, &b, &q, &r).map_err(|e| CliError::input(format!("{}: LQR (Eq. 57): {e}", args.plant.display())))?;
    let dde = DelayedSecondOrder::lqr(&loaded.linear, &care.gain).to_dde().map_err(CliError::failed)?;
    let abscissa = rightmost(&dde, 0.0, &SpectrumOptions::default())?.abscissa();
    if let Some(out) = &args.out {
        let c = ControllerFile {
            plant: loaded.file.name.clone(),
            dof: n,
            inputs: m,
            note: "pdp-design lqr (Eq. 57, u = -K_sf [q; q'])".into(),
            abscissa: Some(informative(abscissa)),
            pdp: None,
            lqr: Some(LqrLaw { state_gain: rows(&care.gain) }),
        };
        write_file(out, &c.to_toml_string())?;
    }
    let json = Json {
        plant: loaded.file.name.clone(),
        state_gain: rows(&care.gain),
        closed_loop: care.closed_loop.iter().map(|s| (s.re, s.im)).collect(),
        abscissa,
        controller_file: args.out.as_ref().map(|p| p.display().to_string()),
    };
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            println!("LQR baseline for {} (Eq. 57): u = -K [q; q'], K = {:?}", json.plant, json.state_gain);
            println!("closed-loop eigenvalues: {:?}", json.closed_loop);
            println!("spectral abscissa {:.6} 1/s", json.abscissa);
            if let Some(f) = &json.controller_file {
                println!("controller file written: {f}");
            }
            Ok(())
        }
    }
}
