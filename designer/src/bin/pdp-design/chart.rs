//! `pdp-design chart`: the stability chart of Fig. 1, as SVG and JSON.

use std::io::{IsTerminal, Write};

use designer::chart::{default_ranges, stability_chart};
use designer::chart_svg::chart_svg;
use designer::mode::ModalEquation;
use designer::spectrum::SpectrumOptions;
use serde::Serialize;

use crate::args::{ChartArgs, Format};
use crate::error::CliError;
use crate::inputs::write_file;
use crate::output::print_json;

#[derive(Serialize)]
struct Summary {
    svg: String,
    json: String,
    grid: usize,
    stable_points: usize,
    max_unstable_roots: usize,
    unresolved: usize,
}

pub fn run(args: &ChartArgs, format: Format) -> Result<(), CliError> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("svg") {
        return Err(CliError::input(format!(
            "--out {}: the chart is written as SVG; name a .svg file",
            args.out.display()
        )));
    }
    let mode = ModalEquation {
        mass: args.mass,
        damping: args.damping,
        stiffness: args.stiffness,
        kp: 0.0,
        kdp: 0.0,
        tau: args.tau,
    };
    let (kp0, kdp0) = default_ranges(args.mass, args.stiffness, args.tau);
    let n = args.resolution as usize;
    let tty = std::io::stderr().is_terminal();
    let mut progress = |done: usize, total: usize| {
        if tty {
            eprint!("\rchart: {done}/{total} columns");
            let _ = std::io::stderr().flush();
        } else if done.is_multiple_of((total / 4).max(1)) {
            eprintln!("chart: {done}/{total} columns");
        }
    };
    let chart = stability_chart(
        &mode,
        args.kp_range.unwrap_or(kp0),
        args.kdp_range.unwrap_or(kdp0),
        n,
        &SpectrumOptions { max_matrix_size: 800, ..SpectrumOptions::default() },
        &mut progress,
    )?;
    if tty {
        eprintln!();
    }
    let json_path = args.out.with_extension("json");
    write_file(&args.out, &chart_svg(&chart, args.mark))?;
    write_file(&json_path, &serde_json::to_string(&chart).map_err(CliError::failed)?)?;
    let all = chart.counts.iter().flatten();
    let summary = Summary {
        svg: args.out.display().to_string(),
        json: json_path.display().to_string(),
        grid: n * n,
        stable_points: all.clone().filter(|c| **c == 0).count(),
        max_unstable_roots: all.copied().max().unwrap_or(0),
        unresolved: chart.unresolved,
    };
    if chart.unresolved > 0 {
        eprintln!("chart: warning: {} grid points were not resolved within the size limit", chart.unresolved);
    }
    match format {
        Format::Json => print_json(&summary),
        Format::Text | Format::Csv => {
            println!(
                "stability chart: {} of {} grid points stable, up to {} roots with Re >= 0; wrote {} and {}",
                summary.stable_points, summary.grid, summary.max_unstable_roots, summary.svg, summary.json
            );
            Ok(())
        }
    }
}
