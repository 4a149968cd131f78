//! `pdp-design pareto`: decay rate against predicted angle RMS under
//! position noise, for the noise-optimal PDP as its decay margin grows, LQR
//! on a filtered derivative as its time constant grows, LQG as its process
//! noise grows, and any controller file (designer::pareto).

use designer::care::lqr;
use designer::pareto::{ParetoPoint, conditions, filtered_family, kalman_family, log_grid, point};
use designer::spectrum::SpectrumOptions;
use designer::under::design::{TauChoice, design_under};
use designer::under::noise_optimal::optimize_noise;
use designer::under::step1::first_order_plant;
use nalgebra::DMatrix;
use plot::{AxisKind, Figure, LegendPosition, series_color};
use serde::Serialize;
use wire::ControllerFile;

use crate::args::{Format, ParetoArgs};
use crate::error::CliError;
use crate::inputs::{load_plant, write_file};
use crate::loop_args::VelocityArg;
use crate::loops::{digital, loop_timing};
use crate::output::print_json;

#[derive(Serialize)]
struct Family {
    name: String,
    knob: &'static str,
    points: Vec<ParetoPoint>,
}

pub fn run(args: &ParetoArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    let timing = loop_timing(&args.timing, 1.0 / args.rate)?;
    let at = conditions(args.rate, args.position_noise_power, 0.0, timing);
    let (a, b) = first_order_plant(&loaded.linear)
        .ok_or_else(|| CliError::input(format!("{}: singular mass matrix", args.plant.display())))?;
    let k = lqr(&a, &b, &DMatrix::identity(2 * n, 2 * n), &DMatrix::identity(m, m))
        .map_err(|e| CliError::input(format!("{}: LQR (Eq. 57): {e}", args.plant.display())))?
        .gain;
    let mut families = vec![
        Family {
            name: "LQR, filtered derivative".into(),
            knob: "time constant, s",
            points: filtered_family(&loaded.linear, &k, &at, &log_grid(1e-4, 0.2, 14)),
        },
        Family {
            name: "LQG".into(),
            knob: "process noise power",
            points: kalman_family(&loaded.linear, &k, &at, &log_grid(1e-8, 1e6, 15)),
        },
    ];
    if let Some(published) = loaded.file.published.as_ref().filter(|_| m < n)
        && let Some(kdp) = &published.kdp
    {
        let tau = published.tau;
        let d = design_under(
            &loaded.linear,
            &DMatrix::identity(2 * n, 2 * n),
            &DMatrix::identity(m, m),
            kdp,
            TauChoice::Given(tau),
            1.0,
            &SpectrumOptions::default(),
        )
        .map_err(|e| CliError::input(format!("{}: the published design: {e}", args.plant.display())))?;
        eprintln!("pdp-design: the noise-optimal PDP at {} decay margins (some seconds each)", args.margins.len());
        let points = args
            .margins
            .iter()
            .filter(|&&margin| d.abscissa <= -margin)
            .filter_map(|&margin| {
                let o = optimize_noise(
                    &loaded.linear,
                    &d.step1.kp,
                    &d.sensitivity,
                    &d.kdp,
                    d.tau,
                    1.0,
                    args.rate,
                    &at.noise,
                    margin,
                )
                .ok()?;
                let taps = (o.tau * args.rate).round() as usize;
                point(
                    &loaded.linear,
                    &designer::sampled::DigitalController::pdp(&(&d.step1.kp + &o.kdp), &-&o.kdp, taps),
                    &at,
                    margin,
                )
            })
            .collect();
        families.insert(0, Family { name: "PDP, noise-optimal".into(), knob: "decay margin, 1/s", points });
    }
    for path in &args.controller {
        let file = ControllerFile::load(path)?;
        file.check_fits(path, n, m)?;
        let c = digital(&file, path, args.rate, VelocityArg::Sensor)?;
        let points = point(&loaded.linear, &c, &at, 0.0).into_iter().collect();
        let name = path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned());
        families.push(Family { name, knob: "-", points });
    }
    let diff = designer::sampled::DigitalController::lqr_difference(&k, 1.0 / args.rate);
    families.push(Family {
        name: "LQR, differenced".into(),
        knob: "-",
        points: point(&loaded.linear, &diff, &at, 0.0).into_iter().collect(),
    });
    write_file(&args.out, &figure(&families, args))?;
    let json_path = args.out.with_extension("json");
    write_file(&json_path, &serde_json::to_string_pretty(&families).map_err(CliError::failed)?)?;
    match format {
        Format::Json => print_json(&families),
        Format::Text | Format::Csv => {
            println!(
                "decay rate against predicted angle RMS at position noise power {:e}, {} Hz ({}):",
                args.position_noise_power,
                args.rate,
                args.out.display()
            );
            for f in &families {
                for p in &f.points {
                    println!(
                        "  {:<26} {} = {:<10.4e} decay {:>8.4} 1/s  angle rms {:.4e}  u rms {:?}",
                        f.name, f.knob, p.knob, p.decay_rate, p.angle_rms, p.input_rms
                    );
                }
            }
            Ok(())
        }
    }
}

fn figure(families: &[Family], args: &ParetoArgs) -> String {
    let all: Vec<&ParetoPoint> = families.iter().flat_map(|f| &f.points).collect();
    let (x0, x1) = all.iter().fold((f64::INFINITY, 0.0_f64), |(a, b), p| (a.min(p.decay_rate), b.max(p.decay_rate)));
    let (y0, y1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.angle_rms.log10()), b.max(p.angle_rms.log10())));
    let title = format!(
        "Decay rate against predicted angle RMS (P = {:e}, {} Hz; lower right is better)",
        args.position_noise_power, args.rate
    );
    let mut fig = Figure::new(
        &title,
        "decay rate -ln(ρ)·rate, 1/s",
        "RMS of the angle vector, rad",
        (0.0_f64.min(x0), x1 * 1.05 + 0.1),
        ((y0 - 0.1).floor(), (y1 + 0.1).ceil()),
    )
    .axes(AxisKind::Linear, AxisKind::Decades)
    .size(960, 640)
    .legend(LegendPosition::TopLeft);
    for (i, f) in families.iter().enumerate() {
        let color = series_color(i);
        let points: Vec<(f64, f64)> = f.points.iter().map(|p| (p.decay_rate, p.angle_rms.log10())).collect();
        if points.len() > 1 {
            fig.line(&points, &plot::LineStyle::solid(&color, 1.5), None);
        }
        fig.markers(&points, &color, if points.len() > 1 { 3.0 } else { 6.0 }, Some(&f.name));
    }
    fig.to_svg()
}
