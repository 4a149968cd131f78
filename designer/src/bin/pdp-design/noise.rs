//! `pdp-design noise`: the predicted steady-state RMS of each controller
//! file's loop under band-limited sensor noise: the exact sampled loop
//! (designer::sampled), or the frequency integral of the continuous loop
//! (designer::noise).

use designer::noise::{Covariance, Feedback, SensorNoise, covariance};
use designer::sampled::{LoopTiming, SampledLoop};
use serde::Serialize;
use wire::ControllerFile;

use crate::args::{Format, NoiseArgs};
use crate::error::CliError;
use crate::inputs::load_plant;
use crate::loop_args::{NoiseMethod, VelocityArg};
use crate::loops::{describe, digital, loop_timing, state_source};
use crate::output::print_json;

#[derive(Serialize)]
struct Prediction {
    controller: String,
    velocity: &'static str,
    method: &'static str,
    position_rms: Vec<f64>,
    velocity_rms: Vec<f64>,
    input_rms: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    spectral_radius: Option<f64>,
}

pub fn run(args: &NoiseArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    let tick = 1.0 / args.rate;
    let noise = SensorNoise {
        position_power: args.position_noise_power,
        velocity_power: args.velocity_noise_power,
        sample_time_s: args.sample_time.unwrap_or(tick),
    };
    let t = &args.timing;
    if args.method == NoiseMethod::Frequency && (t.miss_probability.is_some() || t.timing_model.is_some()) {
        return Err(CliError::input(
            "--miss-probability, --timing-model: only with --method sampled (a jump-linear second moment)",
        ));
    }
    if args.method == NoiseMethod::Sampled && (noise.sample_time_s - tick).abs() > 1e-9 * tick {
        return Err(CliError::input(format!(
            "--sample-time {}: the sampled method takes one noise sample per tick ({tick} s); use --method frequency",
            noise.sample_time_s
        )));
    }
    let timing = match args.method {
        NoiseMethod::Sampled => loop_timing(t, tick)?,
        NoiseMethod::Frequency => LoopTiming::constant(t.latency.unwrap_or(0.0)),
    };
    let mut predictions = Vec::new();
    for path in &args.controller {
        let file = ControllerFile::load(path)?;
        file.check_fits(path, n, m)?;
        let velocity = state_source(&file, args.velocity);
        let fail = |e: &dyn std::fmt::Display| CliError::input(format!("{}: {e}", path.display()));
        let (c, radius): (Covariance, Option<f64>) = match args.method {
            NoiseMethod::Sampled => {
                let controller = digital(&file, path, args.rate, args.velocity)?;
                let sampled =
                    SampledLoop::with_timing(&loaded.linear, &controller, args.rate, &timing).map_err(|e| fail(&e))?;
                let radius = sampled.stability().map_err(|e| fail(&e))?.radius;
                (sampled.covariance(&noise).map_err(|e| fail(&e))?, Some(radius))
            }
            NoiseMethod::Frequency => {
                if file.lqr.as_ref().is_some_and(wire::LqrLaw::is_position_only) {
                    return Err(fail(&"an estimator runs at the tick rate: use --method sampled"));
                }
                let differenced = (args.velocity == VelocityArg::Difference).then_some(tick);
                let feedback = Feedback::of_controller(&file, differenced).map_err(|e| fail(&e))?;
                let latency = timing.latencies[0].1;
                (covariance(&loaded.linear, &feedback, &noise, tick / 2.0 + latency).map_err(|e| fail(&e))?, None)
            }
        };
        predictions.push(Prediction {
            controller: path.display().to_string(),
            velocity,
            method: match args.method {
                NoiseMethod::Sampled => "sampled",
                NoiseMethod::Frequency => "frequency",
            },
            position_rms: c.position_rms(),
            velocity_rms: c.velocity_rms(),
            input_rms: c.input_rms(),
            spectral_radius: radius,
        });
    }
    match format {
        Format::Json => print_json(&predictions),
        Format::Text | Format::Csv => {
            let how = match args.method {
                NoiseMethod::Sampled => format!("the exact sampled loop{}", describe(&timing)),
                NoiseMethod::Frequency => "the frequency integral, hold as half a tick of delay".into(),
            };
            println!(
                "{} at {} Hz, noise power {:e} on positions and {:e} on velocities, held {} s ({how}, linearized, steady state):",
                loaded.file.name, args.rate, noise.position_power, noise.velocity_power, noise.sample_time_s
            );
            let names = loaded.plant.coordinates();
            for p in &predictions {
                let q: Vec<String> = names.iter().zip(&p.position_rms).map(|(c, v)| format!("{c} {v:.4e}")).collect();
                let u: Vec<String> = p.input_rms.iter().map(|v| format!("{v:.4e}")).collect();
                println!("  {} (velocity: {}): rms {}; u rms {}", p.controller, p.velocity, q.join(", "), u.join(", "));
            }
            Ok(())
        }
    }
}
