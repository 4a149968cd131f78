//! `pdp-design simulate`: the nonlinear check of one or more controller
//! files (Fig. 3 for the manipulator, Fig. 7 for the pendulum).

use std::path::PathBuf;

use designer::simulate::{Trajectory, simulate};
use plot::{Figure, LineStyle, series_color};
use serde::Serialize;
use wire::ControllerFile;

use crate::args::{Format, SimulateArgs};
use crate::error::CliError;
use crate::inputs::{load_plant, write_file};
use crate::output::print_json;

#[derive(Serialize)]
struct RunJson {
    controller: String,
    final_deviation: f64,
    peak_deviation: f64,
    samples: usize,
}

pub fn run(args: &SimulateArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    if args.initial.0.len() != n {
        return Err(CliError::input(format!(
            "--initial: has {} values but the plant has {n} coordinates",
            args.initial.0.len()
        )));
    }
    let mut runs = Vec::new();
    for path in &args.controller {
        let c = ControllerFile::load(path)?;
        c.check_fits(path, n, m)?;
        let t = simulate(&loaded.plant, &c, args.rate, args.duration, &args.initial.0)
            .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
        runs.push((path.clone(), t));
    }
    if let Some(out) = &args.out {
        write_file(out, &figure(&runs, &loaded.plant.coordinates(), &loaded.file.name))?;
    }
    let json: Vec<RunJson> = runs
        .iter()
        .map(|(p, t)| RunJson {
            controller: p.display().to_string(),
            final_deviation: t.final_deviation(),
            peak_deviation: t.position.iter().flatten().fold(0.0, |a: f64, v| a.max(v.abs())),
            samples: t.time.len(),
        })
        .collect();
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            println!(
                "{} from q = {:?}, {} s at {} Hz (nonlinear model, exact delay line):",
                loaded.file.name, args.initial.0, args.duration, args.rate
            );
            for r in &json {
                println!(
                    "  {:<40} final max|q| = {:.3e}, peak max|q| = {:.4}",
                    r.controller, r.final_deviation, r.peak_deviation
                );
            }
            if let Some(out) = &args.out {
                println!("  picture: {}", out.display());
            }
            Ok(())
        }
    }
}

fn figure(runs: &[(PathBuf, Trajectory)], names: &[String], plant: &str) -> String {
    let t_end = runs.iter().filter_map(|(_, t)| t.time.last().copied()).fold(0.0, f64::max);
    let peak = runs.iter().flat_map(|(_, t)| t.position.iter().flatten()).fold(0.0_f64, |a, v| a.max(v.abs()));
    let title = format!("{plant}: nonlinear response under PDP/LQR control");
    let mut fig = Figure::new(&title, "t, s", "angle, rad", (0.0, t_end), (-1.1 * peak, 1.1 * peak)).size(900, 520);
    for (r, (path, t)) in runs.iter().enumerate() {
        let stem = path.file_stem().map_or(String::new(), |s| s.to_string_lossy().into_owned());
        for (i, name) in names.iter().enumerate() {
            let points: Vec<(f64, f64)> = t.time.iter().zip(&t.position).map(|(s, q)| (*s, q[i])).collect();
            // One colour per (controller, coordinate); later controllers dashed.
            let color = series_color(r * names.len() + i);
            let style = if r == 0 { LineStyle::solid(&color, 1.8) } else { LineStyle::dashed(&color, 1.8) };
            fig.line(&points, &style, Some(&format!("{name} ({stem})")));
        }
    }
    fig.to_svg()
}
