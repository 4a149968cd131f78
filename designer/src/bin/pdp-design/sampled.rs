//! `pdp-design sampled`: the exact sampled loop the stack runs, for each
//! controller file: spectral radius, the equivalent decay rate
//! `ln(ρ) · rate` beside the delay equation's spectral abscissa, and
//! (`--min-rate`) the lowest rate at which it is still stable.

use designer::closed_loop::{DelayedSecondOrder, gain_matrix as matrix};
use designer::sampled::SampledLoop;
use designer::sampled::rate::{RateError, check_budget, first_stable_rate, lowest_stable_rate};
use designer::spectrum::{SpectrumOptions, rightmost};
use models::LinearPlant;
use serde::Serialize;
use wire::ControllerFile;

use crate::args::{Format, SampledArgs};
use crate::error::CliError;
use crate::inputs::load_plant;
use crate::loop_args::VelocityArg;
use crate::loops::{digital, state_source};
use crate::output::print_json;

#[derive(Serialize)]
struct Json {
    controller: String,
    velocity: &'static str,
    rate_hz: f64,
    latency_s: f64,
    states: usize,
    spectral_radius: f64,
    decay_rate: f64,
    /// The continuous delay equation's spectral abscissa (PDP, LQR on a sensor).
    #[serde(skip_serializing_if = "Option::is_none")]
    continuous_abscissa: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    min_rate_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    unstable_below_hz: Option<f64>,
}

pub fn run(args: &SampledArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    let tick = 1.0 / args.rate;
    if args.latency >= tick {
        return Err(CliError::input(format!(
            "--latency {}: a command that arrives a tick or more after its sample misses its tick; give a latency below {tick} s",
            args.latency
        )));
    }
    let mut out = Vec::new();
    for path in &args.controller {
        let file = ControllerFile::load(path)?;
        file.check_fits(path, n, m)?;
        let fail = |e: &dyn std::fmt::Display| CliError::input(format!("{}: {e}", path.display()));
        if args.min_rate {
            check_budget(&loaded.linear, &file, args.rate).map_err(|e| fail(&format!("--min-rate: {e}")))?;
        }
        let controller = digital(&file, path, args.rate, args.velocity)?;
        let sampled = SampledLoop::new(&loaded.linear, &controller, args.rate, args.latency).map_err(|e| fail(&e))?;
        let stability = sampled.stability().map_err(|e| CliError::failed(format!("{}: {e}", path.display())))?;
        let search = |e: RateError| match e {
            RateError::Sampled(e) => CliError::failed(format!("{}: {e}", path.display())),
            e => CliError::input(format!("{}: --min-rate: {e}", path.display())),
        };
        let velocity = args.velocity.source();
        if stability.radius >= 1.0 {
            let from = first_stable_rate(&loaded.linear, &file, velocity, args.rate, args.latency).map_err(search)?;
            return Err(CliError::input(format!(
                "{}: --rate {}: the sampled loop is unstable (spectral radius {:.6}); it is stable from {} Hz (unstable at {} Hz)",
                path.display(),
                args.rate,
                stability.radius,
                show_hz(from.stable_hz),
                from.unstable_hz.map_or("-".into(), show_hz)
            )));
        }
        let bound = if args.min_rate {
            Some(lowest_stable_rate(&loaded.linear, &file, velocity, args.rate, args.latency).map_err(search)?)
        } else {
            None
        };
        out.push(Json {
            controller: path.display().to_string(),
            velocity: state_source(&file, args.velocity),
            rate_hz: args.rate,
            latency_s: args.latency,
            states: stability.states,
            spectral_radius: stability.radius,
            decay_rate: stability.decay_rate,
            continuous_abscissa: continuous_abscissa(&loaded.linear, &file, args.velocity)?,
            min_rate_hz: bound.as_ref().map(|b| b.stable_hz),
            unstable_below_hz: bound.and_then(|b| b.unstable_hz),
        });
    }
    match format {
        Format::Json => print_json(&out),
        Format::Text | Format::Csv => {
            for j in &out {
                println!(
                    "{} (velocity: {}) at {} Hz, latency {} s: {} states, spectral radius {:.9}, decay rate ln(rho) * rate = {:.4} 1/s{}",
                    j.controller,
                    j.velocity,
                    j.rate_hz,
                    j.latency_s,
                    j.states,
                    j.spectral_radius,
                    j.decay_rate,
                    j.continuous_abscissa
                        .map_or(String::new(), |a| format!(" (the delay equation's abscissa {a:.4} 1/s)"))
                );
                if let Some(r) = j.min_rate_hz {
                    let below = j
                        .unstable_below_hz
                        .map_or("no lower rate was unstable".into(), |u| format!("unstable at {}", show_hz(u)));
                    println!("  lowest rate still stable: {} Hz ({below})", show_hz(r));
                }
            }
            Ok(())
        }
    }
}

fn show_hz(r: f64) -> String {
    if (r - r.round()).abs() < 1e-6 * r { format!("{}", r.round()) } else { format!("{r:.4}") }
}

/// The spectral abscissa of the continuous loop, where the law has one (PDP,
/// LQR reading a velocity sensor).
fn continuous_abscissa(
    plant: &LinearPlant,
    file: &ControllerFile,
    velocity: VelocityArg,
) -> Result<Option<f64>, CliError> {
    let system = match (&file.pdp, &file.lqr) {
        (Some(p), _) => DelayedSecondOrder::pdp(plant, &matrix(&p.position_gain), &matrix(&p.delayed_gain), p.tau_s),
        (None, Some(l)) if !l.is_position_only() && velocity == VelocityArg::Sensor => {
            DelayedSecondOrder::lqr(plant, &matrix(&l.state_gain))
        }
        _ => return Ok(None),
    };
    let dde = system.to_dde().map_err(CliError::failed)?;
    Ok(Some(rightmost(&dde, 0.0, &SpectrumOptions::default())?.abscissa()))
}
