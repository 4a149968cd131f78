//! `pdp-design noise`: the predicted steady-state RMS of each controller
//! file's loop under band-limited sensor noise (designer::noise).

use designer::noise::{Feedback, SensorNoise, covariance};
use serde::Serialize;
use wire::ControllerFile;

use crate::args::{Format, NoiseArgs, VelocityArg};
use crate::error::CliError;
use crate::inputs::load_plant;
use crate::output::print_json;

#[derive(Serialize)]
struct Prediction {
    controller: String,
    velocity: &'static str,
    position_rms: Vec<f64>,
    velocity_rms: Vec<f64>,
    input_rms: Vec<f64>,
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
    let mut predictions = Vec::new();
    for path in &args.controller {
        let file = ControllerFile::load(path)?;
        file.check_fits(path, n, m)?;
        let differenced = (args.velocity == VelocityArg::Difference).then_some(tick);
        let feedback = Feedback::of_controller(&file, differenced)
            .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
        let velocity = match (&file.pdp, args.velocity) {
            (Some(_), _) => "none",
            (None, VelocityArg::Sensor) => "sensor",
            (None, VelocityArg::Difference) => "difference",
        };
        let c = covariance(&loaded.linear, &feedback, &noise, tick / 2.0 + args.latency)
            .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
        predictions.push(Prediction {
            controller: path.display().to_string(),
            velocity,
            position_rms: c.position_rms(),
            velocity_rms: c.velocity_rms(),
            input_rms: c.input_rms(),
        });
    }
    match format {
        Format::Json => print_json(&predictions),
        Format::Text | Format::Csv => {
            println!(
                "{} at {} Hz (latency {} s), noise power {:e} on positions and {:e} on velocities, held {} s (linearized, steady state):",
                loaded.file.name,
                args.rate,
                args.latency,
                noise.position_power,
                noise.velocity_power,
                noise.sample_time_s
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
