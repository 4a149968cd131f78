//! `pdp-design roots`: the rightmost roots of any controller file on a plant.

use designer::closed_loop::{DelayedSecondOrder, gain_matrix as matrix};
use designer::spectrum::{SpectrumOptions, rightmost};
use serde::Serialize;
use wire::ControllerFile;

use crate::args::{Format, Method, RootsArgs};
use crate::error::CliError;
use crate::inputs::{LoadedPlant, load_plant};
use crate::loop_args::VelocityArg;
use crate::loops::{digital, state_source};
use crate::output::{RootJson, print_json, root_text};

#[derive(Serialize)]
struct Json {
    plant: String,
    controller: String,
    law: &'static str,
    tau: f64,
    abscissa: f64,
    stable: bool,
    unstable_roots: usize,
    roots: Vec<RootJson>,
}

pub fn run(args: &RootsArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let c = ControllerFile::load(&args.controller)?;
    c.check_fits(&args.controller, loaded.plant.dof(), loaded.plant.inputs())?;
    let (system, law, tau) = match (&c.pdp, &c.lqr) {
        (Some(p), _) => (
            DelayedSecondOrder::pdp(&loaded.linear, &matrix(&p.position_gain), &matrix(&p.delayed_gain), p.tau_s),
            "pdp: u = -P q(t) - D q(t - tau)",
            p.tau_s,
        ),
        (None, Some(l)) if l.is_position_only() => return sampled(args, &loaded, &c, format),
        (None, Some(l)) => {
            (DelayedSecondOrder::lqr(&loaded.linear, &matrix(&l.state_gain)), "lqr: u = -K [q; q']", 0.0)
        }
        (None, None) => return Err(CliError::input(format!("{}: file: no law", args.controller.display()))),
    };
    if let Method::Pade(order) = args.method {
        return pade(&system, order, args.window, format);
    }
    let spectrum = rightmost(&system, args.window, &SpectrumOptions::default())?;
    let json = Json {
        plant: loaded.file.name.clone(),
        controller: args.controller.display().to_string(),
        law,
        tau,
        abscissa: spectrum.abscissa(),
        stable: spectrum.unstable_count() == 0,
        unstable_roots: spectrum.unstable_count(),
        roots: spectrum.roots.iter().map(RootJson::from).collect(),
    };
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            println!("{} under {} ({}, tau = {} s)", json.plant, json.controller, json.law, json.tau);
            let verdict = if json.stable {
                "asymptotically stable".to_owned()
            } else {
                format!("NOT stable: {} roots with Re >= 0", json.unstable_roots)
            };
            println!("spectral abscissa {:.10} 1/s: {verdict}", json.abscissa);
            for r in &spectrum.roots {
                println!("  {}", root_text(r));
            }
            Ok(())
        }
    }
}

#[derive(Serialize)]
struct PadeJson {
    method: String,
    approximate: bool,
    abscissa: f64,
    roots: Vec<(f64, f64)>,
}

/// The Padé roots, labelled approximate.
fn pade(system: &DelayedSecondOrder, order: usize, window: f64, format: Format) -> Result<(), CliError> {
    let roots = designer::pade::pade_roots(system, order).map_err(CliError::failed)?;
    let abscissa = roots.first().map_or(f64::NEG_INFINITY, |s| s.re);
    let shown: Vec<(f64, f64)> = roots.iter().filter(|s| s.re >= abscissa - window).map(|s| (s.re, s.im)).collect();
    let json = PadeJson { method: format!("pade:{order}"), approximate: true, abscissa, roots: shown };
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            println!(
                "APPROXIMATE: e^(-s tau) replaced by its [{order}/{order}] Padé approximant (it adds {order} spurious roots per delayed channel)"
            );
            println!("approximate spectral abscissa {:.10} 1/s", json.abscissa);
            for (re, im) in &json.roots {
                println!("  {re:>14.8} {} {:.8}i", if *im < 0.0 { '-' } else { '+' }, im.abs());
            }
            Ok(())
        }
    }
}

#[derive(Serialize)]
struct SampledJson {
    plant: String,
    controller: String,
    law: String,
    rate_hz: f64,
    spectral_radius: f64,
    decay_rate: f64,
    stable: bool,
    dominant: Vec<(f64, f64)>,
}

/// An LQR law on an estimator runs at the tick rate: its loop's stability is
/// the exact sampled loop's (plant, hold, estimator, gain).
fn sampled(args: &RootsArgs, loaded: &LoadedPlant, c: &ControllerFile, format: Format) -> Result<(), CliError> {
    let kalman_rate = c.lqr.as_ref().and_then(|l| l.kalman.as_ref()).map(|k| k.rate_hz);
    let rate = args.rate.or(kalman_rate).unwrap_or(1000.0);
    let controller = digital(c, &args.controller, rate, VelocityArg::Sensor)?;
    let stability = designer::sampled::SampledLoop::new(&loaded.linear, &controller, rate, 0.0)
        .and_then(|l| l.stability())
        .map_err(|e| CliError::failed(format!("{}: {e}", args.controller.display())))?;
    let json = SampledJson {
        plant: loaded.file.name.clone(),
        controller: args.controller.display().to_string(),
        law: format!("lqr on a {} estimate: u_k = -K x̂_k, sampled", state_source(c, VelocityArg::Sensor)),
        rate_hz: rate,
        spectral_radius: stability.radius,
        decay_rate: stability.decay_rate,
        stable: stability.radius < 1.0,
        dominant: stability.dominant.iter().map(|z| (z.re, z.im)).collect(),
    };
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            println!("{} under {} ({}) at {} Hz", json.plant, json.controller, json.law, json.rate_hz);
            let verdict = if json.stable { "asymptotically stable" } else { "NOT stable" };
            println!(
                "sampled loop: spectral radius {:.9}, decay rate ln(rho) * rate = {:.6} 1/s: {verdict}",
                json.spectral_radius, json.decay_rate
            );
            for (re, im) in &json.dominant {
                println!("  z = {re:.9} {} {:.9}i", if *im < 0.0 { '-' } else { '+' }, im.abs());
            }
            Ok(())
        }
    }
}
