//! `noise-proc`: adds band-limited white noise to the plant's measurement and
//! publishes the sensor sample. See `--help`.

use std::process::ExitCode;
use std::time::Instant;

use bus::args::{BusArgs, seconds};
use bus::handshake::await_length;
use bus::port::{MEASUREMENT, SENSOR};
use bus::relay::{closing_line, relay};
use bus::{Bus, nodes, os};
use clap::Parser;
use noise_proc::{Injecting, NoiseInjector};
use wire::cli::{Failure, finish};

/// The sensor-noise injector: i.i.d. Gaussian samples of variance P / Ts,
/// held for Ts, on positions and velocities; power 0 passes samples through.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// Noise power (PSD height) on every position, units^2 s.
    #[arg(long, default_value_t = 0.0, value_name = "P")]
    position_noise_power: f64,
    /// Noise power on every velocity, (units/s)^2 s.
    #[arg(long, default_value_t = 0.0, value_name = "P")]
    velocity_noise_power: f64,
    /// Sample time Ts of the noise, s.
    #[arg(long, default_value_t = 0.001, value_name = "S")]
    sample_time: f64,
    /// Seed of the noise streams.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    bus: BusArgs,
}

fn main() -> ExitCode {
    match wire::cli::parse::<Args>("noise-proc") {
        Ok(args) => finish("noise-proc", run(&args)),
        Err(code) => code,
    }
}

fn run(args: &Args) -> Result<(), Failure> {
    let start = Instant::now();
    for (flag, p) in
        [("--position-noise-power", args.position_noise_power), ("--velocity-noise-power", args.velocity_noise_power)]
    {
        if !(p >= 0.0) || !p.is_finite() {
            return Err(Failure::input(format!("{flag} {p}: must be a finite number >= 0")));
        }
    }
    let ts = seconds("--sample-time", args.sample_time)?;
    let ts_ns = u64::try_from(ts.as_nanos()).unwrap_or(u64::MAX);
    if ts_ns < 1_000 {
        return Err(Failure::input(format!("--sample-time {}: must be at least 1 us", args.sample_time)));
    }
    let noise = NoiseInjector::new(args.position_noise_power, args.velocity_noise_power, ts_ns, args.seed);
    let domain = args.bus.domain()?;
    let silence = args.bus.silence()?;
    os::catch_termination();
    let bus = Bus::join(&domain, nodes::NOISE).map_err(Failure::failed)?;
    let input = bus.latest(MEASUREMENT).map_err(Failure::failed)?;
    // Sized as the plant's measurement (noise-proc reads no plant file).
    let values = await_length(&bus, MEASUREMENT, nodes::PLANT, silence.startup).map_err(Failure::failed)?;
    let output = bus.outlet(SENSOR, values).map_err(Failure::failed)?;
    let relayed =
        relay((&bus, nodes::PLANT), &input, &output, silence, Injecting::new(noise)).map_err(Failure::failed)?;
    wire::say!("{}", closing_line("noise-proc", &relayed, start.elapsed()));
    Ok(())
}
