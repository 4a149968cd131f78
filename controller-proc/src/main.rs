//! `controller-proc`: runs a controller file from `pdp-design` on the sensor
//! samples of a domain and publishes the commands. See `--help`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use bus::args::BusArgs;
use bus::message::{OwnedCommand, StateSample};
use bus::port::{COMMAND, SENSOR};
use bus::relay::{closing_line, relay};
use bus::{Bus, nodes, os};
use clap::Parser;
use controller_proc::{Controller, Velocity};
use wire::cli::{Failure, finish};
use wire::law::{ControlLaw, DelayRounding, LawError};
use wire::{ControllerFile, PlantFile};

/// The controller process: u = -P q - D q(t - tau) (PDP) or u = -K [q; q']
/// (LQR) on every sensor sample.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// Controller file (`pdp-design ... --out`).
    #[arg(long, value_name = "FILE")]
    controller: PathBuf,
    /// Plant file: the controller must fit it.
    #[arg(long, value_name = "FILE")]
    plant: PathBuf,
    /// Tick rate, Hz (the plant's); tau must be a whole number of ticks.
    #[arg(long, value_name = "HZ")]
    rate: u32,
    /// Round a delay that is not a whole number of ticks instead of refusing it.
    #[arg(long)]
    round_delay: bool,
    /// A plain LQR law's velocities: the sensor's, or a backward difference
    /// of positions (a file with an estimator has its own).
    #[arg(long, value_enum, default_value_t = Velocity::Sensor)]
    velocity: Velocity,
    /// Saturate every input to [-U, U].
    #[arg(long, value_name = "U")]
    saturation: Option<f64>,
    /// Fault injection, to exercise the plant's command validation: from
    /// tick N on, send NaN for every input.
    #[arg(long, value_name = "N")]
    fault_nan_from: Option<u64>,
    /// The process whose presence means the clock runs: plant-proc on its
    /// own host; on a host of its own, the bridge to the plant's
    /// (`pdp-bridge`).
    #[arg(long, default_value = nodes::PLANT, value_name = "NODE")]
    clock: String,
    #[command(flatten)]
    bus: BusArgs,
}

fn main() -> ExitCode {
    match wire::cli::parse::<Args>("controller-proc") {
        Ok(args) => finish("controller-proc", run(&args)),
        Err(code) => code,
    }
}

fn run(args: &Args) -> Result<(), Failure> {
    let start = Instant::now();
    let controller = build(args)?;
    let domain = args.bus.domain()?;
    let silence = args.bus.silence()?;
    os::catch_termination();
    let bus = Bus::join(&domain, nodes::CONTROLLER).map_err(Failure::failed)?;
    // Input before output: a command publisher tells the plant we listen.
    let input = bus.latest(SENSOR).map_err(Failure::failed)?;
    let output = bus.outlet(COMMAND, controller.inputs()).map_err(Failure::failed)?;
    let mut controller = controller;
    let mut foreign = false;
    let relayed = relay((&bus, &args.clock), &input, &output, silence, |sample: &StateSample<'_>, command: &mut OwnedCommand| {
        if !sample.is_of(controller.dof()) && !std::mem::replace(&mut foreign, true) {
            wire::say!(
                "controller-proc: tick {}: a sample of {} coordinates ({} values) for a controller of {}: not answered (is plant-proc running another plant file? further ones are dropped silently)",
                sample.seq,
                sample.dof,
                sample.values.len(),
                controller.dof()
            );
        }
        let lost = controller.lost();
        let answered = controller.step(sample, command);
        if controller.lost() > lost {
            let age_ms = os::monotonic_ns().saturating_sub(sample.stamps.plant_publish_ns) as f64 / 1e6;
            wire::say!(
                "controller-proc: sequence gap: the {} samples before tick {} never arrived; tick {} is {age_ms:.1} ms old (the input reads the newest sample: one it fell behind on is skipped)",
                controller.lost() - lost,
                sample.seq,
                sample.seq
            );
        }
        if !answered {
            return false;
        }
        if args.fault_nan_from.is_some_and(|n| sample.seq >= n) {
            command.values.fill(f64::NAN);
        }
        command.stamps.command_publish_ns = os::monotonic_ns();
        true
    })
    .map_err(Failure::failed)?;
    wire::say!("{}; {} sequence gaps", closing_line("controller-proc", &relayed, start.elapsed()), controller.gaps());
    Ok(())
}

/// The controller of the files and flags, or the one-line reason it cannot run.
fn build(args: &Args) -> Result<Controller, Failure> {
    let file = ControllerFile::load(&args.controller)?;
    let plant = PlantFile::load(&args.plant)?;
    file.check_fits(&args.controller, plant.dof(), plant.inputs())?;
    if args.rate == 0 {
        return Err(Failure::input("--rate 0: must be a positive number of ticks per second"));
    }
    if let Some(u) = args.saturation
        && !(u > 0.0 && u.is_finite())
    {
        return Err(Failure::input(format!("--saturation {u}: must be a positive number")));
    }
    let rounding = if args.round_delay { DelayRounding::Nearest } else { DelayRounding::Refuse };
    let law = ControlLaw::new(&file, f64::from(args.rate), rounding).map_err(|e| {
        let hint = if matches!(e, LawError::FractionalDelay { .. }) { " (or pass --round-delay)" } else { "" };
        let field = if matches!(e, LawError::RateMismatch { .. }) { "lqr.kalman.rate_hz" } else { "pdp.tau_s" };
        Failure::input(format!("{}: {field}: {e}{hint}", args.controller.display()))
    })?;
    let law = args
        .velocity
        .apply(law)
        .map_err(|e| Failure::input(format!("--velocity difference: {}: {e}", args.controller.display())))?;
    Ok(Controller::new(law.saturating(args.saturation)))
}
