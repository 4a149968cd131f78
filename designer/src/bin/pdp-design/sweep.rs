//! `pdp-design sweep`: the rightmost root as the delay varies (Fig. 6).

use designer::sweep::{SweepOptions, tau_sweep};
use designer::under::design::closed_loop;
use designer::under::step1::position_feedback;
use nalgebra::DMatrix;
use plot::{Figure, LineStyle, series_color};
use serde::Serialize;

use crate::args::{Format, SweepArgs};
use crate::error::CliError;
use crate::inputs::{load_plant, write_file};
use crate::output::print_json;
use crate::weights::weights;

#[derive(Serialize)]
struct Curve {
    kdp: Vec<f64>,
    abscissa: Vec<f64>,
    min_tau: f64,
    min_abscissa: f64,
    zero_crossings: Vec<f64>,
}

#[derive(Serialize)]
struct Json {
    plant: String,
    kp: Vec<f64>,
    tau: Vec<f64>,
    curves: Vec<Curve>,
}

pub fn run(args: &SweepArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    let kp = match &args.kp {
        Some(k) if k.0.len() == n * m => DMatrix::from_row_slice(m, n, &k.0),
        Some(k) => {
            return Err(CliError::input(format!("--kp: has {} values, the plant needs {} (m x n)", k.0.len(), n * m)));
        }
        None => {
            let (q, r) = weights(&args.weights, n, m)?;
            position_feedback(&loaded.linear, &q, &r)
                .map_err(|e| CliError::input(format!("{}: step 1: {e}", args.plant.display())))?
                .kp
        }
    };
    let points = args.points as usize;
    let taus: Vec<f64> = (0..points).map(|i| args.tau_max * i as f64 / (points - 1) as f64).collect();
    let mut curves = Vec::new();
    for kdp in &args.kdp {
        if kdp.0.len() != n * m {
            return Err(CliError::input(format!(
                "--kdp: has {} values, the plant needs {} (m x n)",
                kdp.0.len(),
                n * m
            )));
        }
        let system = closed_loop(&loaded.linear, &kp, &DMatrix::from_row_slice(m, n, &kdp.0), 0.0);
        let sweep = tau_sweep(&system, &taus, &SweepOptions::default()).map_err(CliError::failed)?;
        let a: Vec<f64> = sweep.points.iter().map(|p| p.abscissa).collect();
        let (i_min, _) =
            a.iter().enumerate().skip(1).fold((0, f64::INFINITY), |b, (i, v)| if *v < b.1 { (i, *v) } else { b });
        let zero_crossings = sweep.zero_crossings.clone();
        curves.push(Curve {
            kdp: kdp.0.clone(),
            min_tau: taus[i_min],
            min_abscissa: a[i_min],
            abscissa: a,
            zero_crossings,
        });
    }
    let json = Json { plant: loaded.file.name.clone(), kp: kp.iter().copied().collect(), tau: taus, curves };
    if let Some(out) = &args.out {
        write_file(out, &figure(&json))?;
    }
    match format {
        Format::Json => print_json(&json),
        Format::Csv => {
            let head: Vec<String> =
                json.curves.iter().map(|c| format!("abscissa_kdp={:?}", c.kdp).replace(',', ";")).collect();
            println!("tau,{}", head.join(","));
            for (i, t) in json.tau.iter().enumerate() {
                let row: Vec<String> = json.curves.iter().map(|c| format!("{:.12e}", c.abscissa[i])).collect();
                println!("{t},{}", row.join(","));
            }
            Ok(())
        }
        Format::Text => {
            println!(
                "{}: rightmost real part for 0 <= tau <= {} s ({} points), Kp = {:?}",
                json.plant, args.tau_max, points, json.kp
            );
            for c in &json.curves {
                println!(
                    "  Kdp = {:?}: minimum {:.6} 1/s at tau = {:.4} s; crosses 0 at tau = {:?}",
                    c.kdp, c.min_abscissa, c.min_tau, c.zero_crossings
                );
            }
            if let Some(out) = &args.out {
                println!("  picture: {}", out.display());
            }
            Ok(())
        }
    }
}

fn figure(j: &Json) -> String {
    let all = j.curves.iter().flat_map(|c| c.abscissa.iter().copied());
    let (lo, hi) = all.fold((0.0_f64, 0.0_f64), |(a, b), v| (a.min(v), b.max(v)));
    let pad = 0.05 * (hi - lo).max(1e-6);
    let t_end = j.tau.last().copied().unwrap_or(1.0);
    let mut fig = Figure::new(
        &format!("{}: real part of the dominant root against the delay (Fig. 6)", j.plant),
        "tau, s",
        "max Re s, 1/s",
        (0.0, t_end),
        (lo - pad, hi + pad),
    )
    .size(900, 560);
    fig.line(&[(0.0, 0.0), (t_end, 0.0)], &LineStyle::dashed("#555555", 1.0), None);
    for (i, c) in j.curves.iter().enumerate() {
        let pts: Vec<(f64, f64)> = j.tau.iter().copied().zip(c.abscissa.iter().copied()).collect();
        fig.line(&pts, &LineStyle::solid(&series_color(i), 2.0), Some(&format!("Kdp = {:?}", c.kdp)));
        fig.markers(&[(c.min_tau, c.min_abscissa)], &series_color(i), 4.0, None);
    }
    fig.to_svg()
}
