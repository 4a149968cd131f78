//! The sampled loop of a controller file, as the commands build it.

use std::path::Path;

use designer::sampled::{DigitalController, LoopTiming};
use wire::ControllerFile;
use wire::timing_model::TimingModel;

use crate::error::CliError;
use crate::loop_args::{TimingArgs, VelocityArg};

/// The law of `file` (read from `path`) at `rate_hz`, a plain LQR's
/// velocities from `velocity` (the other laws read none, or have their own).
pub fn digital(
    file: &ControllerFile,
    path: &Path,
    rate_hz: f64,
    velocity: VelocityArg,
) -> Result<DigitalController, CliError> {
    DigitalController::of_file(file, rate_hz, velocity.source())
        .map_err(|e| CliError::input(format!("{}: {e}", path.display())))
}

/// What the law reads besides the positions: `none` (PDP), `sensor`,
/// `difference`, `filtered`, `kalman`.
pub fn state_source(file: &ControllerFile, velocity: VelocityArg) -> &'static str {
    match (&file.pdp, &file.lqr) {
        (Some(_), _) | (None, None) => "none",
        (None, Some(l)) if l.filtered_derivative.is_some() => "filtered",
        (None, Some(l)) if l.kalman.is_some() => "kalman",
        (None, Some(_)) => match velocity {
            VelocityArg::Sensor => "sensor",
            VelocityArg::Difference => "difference",
        },
    }
}

/// Equally likely latencies a timing model's distribution becomes.
const LATENCY_POINTS: usize = 16;

/// The loop timing of the flags, for a tick of `tick_s`.
pub fn loop_timing(args: &TimingArgs, tick_s: f64) -> Result<LoopTiming, CliError> {
    if let Some(path) = &args.timing_model {
        if args.latency.is_some() || args.miss_probability.is_some() {
            return Err(CliError::input("--timing-model: give it alone, or --latency and --miss-probability"));
        }
        let model = TimingModel::load(path)?;
        return Ok(LoopTiming::of_model(&model, args.timing_scale, tick_s, LATENCY_POINTS));
    }
    if args.timing_scale != 1.0 {
        return Err(CliError::input("--timing-scale: only with --timing-model"));
    }
    let latency = args.latency.unwrap_or(0.0);
    if latency >= tick_s {
        return Err(CliError::input(format!(
            "--latency {latency}: a command that arrives a tick or more after its sample misses its tick; give a latency below {tick_s} s, or --miss-probability (or --method frequency, where a latency is a pure input delay)"
        )));
    }
    let p = args.miss_probability.unwrap_or(0.0);
    if p >= 1.0 {
        return Err(CliError::input(format!("--miss-probability {p}: must be below 1")));
    }
    Ok(LoopTiming::with_misses(latency, p))
}

/// The timing in words, for the commands' headers.
pub fn describe(t: &LoopTiming) -> String {
    let mean: f64 = t.latencies.iter().map(|(p, l)| p * l).sum::<f64>() / (1.0 - t.miss_probability);
    let jitter = if t.latencies.len() > 1 {
        format!(" ({} latencies, mean {:.1} us)", t.latencies.len(), mean * 1e6)
    } else {
        format!(" (latency {} s)", mean)
    };
    format!(
        "{jitter}{}",
        if t.miss_probability > 0.0 {
            format!(", {:.3e} of commands missing their tick", t.miss_probability)
        } else {
            String::new()
        }
    )
}
