//! `pdp-design region`: the feasible region of Eq. (36) on the
//! `(kdp1, kdp2)` plane (Fig. 5).

use designer::under::sensitivity::sensitivities;
use designer::under::step1::position_feedback;
use plot::{Figure, HalfPlane, LineStyle, series_color};
use serde::Serialize;

use crate::args::{Format, RegionArgs};
use crate::error::CliError;
use crate::inputs::{load_plant, write_file};
use crate::output::print_json;
use crate::weights::weights;

#[derive(Serialize)]
struct Json {
    svg: String,
    inequalities: Vec<Vec<f64>>,
    mark: Option<(f64, f64)>,
    mark_feasible: Option<bool>,
}

pub fn run(args: &RegionArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    if n * m != 2 {
        return Err(CliError::input(format!(
            "{}: Kdp has {} entries; the region is drawn for 2 (m n = 2)",
            args.plant.display(),
            n * m
        )));
    }
    let (q, r) = weights(&args.weights, n, m)?;
    let step1 = position_feedback(&loaded.linear, &q, &r)
        .map_err(|e| CliError::input(format!("{}: step 1: {e}", args.plant.display())))?;
    let s = sensitivities(&loaded.linear, &step1.eigenpairs);
    let published =
        loaded.file.published.as_ref().and_then(|p| p.kdp.as_ref()).and_then(|k| (k.len() == 2).then(|| (k[0], k[1])));
    let mark = args.mark.or(published);
    let extent = args.extent.unwrap_or_else(|| mark.map_or(30.0, |(a, b)| 2.5 * a.abs().max(b.abs())));
    let mut fig = Figure::new(
        &format!("{}: Kdp with every eigenvalue moving left as tau grows from 0 (Eq. 36, Fig. 5)", loaded.file.name),
        "kdp1",
        "kdp2",
        (-extent, extent),
        (-extent, extent),
    )
    .size(760, 700);
    let halves: Vec<HalfPlane> = s.iter().map(|x| HalfPlane::new(0.0, x.coeffs[0], x.coeffs[1])).collect();
    fig.region(&halves, "#9fd89f", 0.9, Some("feasible: every inequality holds"));
    for (i, (h, x)) in halves.iter().zip(&s).enumerate() {
        let label = format!("{:.3} kdp1 {:+.3} kdp2 = 0 (s = {:.4}i)", x.coeffs[0], x.coeffs[1], x.s.im);
        fig.boundary(h, &LineStyle::solid(&series_color(i + 1), 1.8), Some(&label));
    }
    let feasible = mark.map(|(a, b)| s.iter().all(|x| x.coeffs[0] * a + x.coeffs[1] * b > 0.0));
    if let Some(p) = mark {
        fig.markers(&[p], "#D55E00", 5.0, Some(&format!("Kdp = [{}, {}]", p.0, p.1)));
    }
    write_file(&args.out, &fig.to_svg())?;
    let json = Json {
        svg: args.out.display().to_string(),
        inequalities: s.iter().map(|x| x.coeffs.clone()).collect(),
        mark,
        mark_feasible: feasible,
    };
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            for (i, c) in json.inequalities.iter().enumerate() {
                println!("({}) {:.4} kdp1 {:+.4} kdp2 > 0", i + 1, c[0], c[1]);
            }
            if let (Some(p), Some(f)) = (mark, feasible) {
                println!("Kdp = [{}, {}]: {}", p.0, p.1, if f { "feasible" } else { "not feasible" });
            }
            println!("picture: {}", json.svg);
            Ok(())
        }
    }
}
