//! `pdp-bridge`: carries the sensor stream and the commands between the
//! plant's host and the controller's over zenoh (TCP). `pdp-stack run FILE
//! --host plant|controller` starts one; see `--help`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use bridge::ready::Side;
use bridge::sides::{Plan, Report, run};
use bus::args::BusArgs;
use bus::os;
use clap::Parser;
use wire::cli::{Failure, finish};

/// One host's end of the hop between hosts.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// The side of the loop this host carries.
    #[arg(long, value_enum)]
    side: Side,
    /// This host's ADDRESS:PORT, where the bridge listens.
    #[arg(long, value_name = "ADDRESS:PORT")]
    listen: String,
    /// The plant's host's ADDRESS:PORT (the controller's side connects to it).
    #[arg(long, value_name = "ADDRESS:PORT")]
    connect: Option<String>,
    /// The plant file: both hosts must run the same.
    #[arg(long, value_name = "FILE")]
    plant: PathBuf,
    /// Hold every arriving message this many microseconds before passing it
    /// on: a slower network, for tests and the benchmark.
    #[arg(long, default_value_t = 0, value_name = "US")]
    delay_us: u64,
    #[command(flatten)]
    bus: BusArgs,
}

fn main() -> ExitCode {
    match wire::cli::parse::<Args>("pdp-bridge") {
        Ok(args) => finish("pdp-bridge", go(&args)),
        Err(code) => code,
    }
}

fn go(args: &Args) -> Result<(), Failure> {
    let start = Instant::now();
    if (args.side == Side::Controller) != args.connect.is_some() {
        return Err(Failure::input("--connect: the controller's side connects to the plant's host, and only it"));
    }
    let plan = Plan {
        side: args.side,
        listen: args.listen.clone(),
        connect: args.connect.clone(),
        plant: args.plant.clone(),
        domain: args.bus.domain()?,
        startup: bus::args::seconds("--startup-timeout", args.bus.startup_timeout)?,
        delay: std::time::Duration::from_micros(args.delay_us),
    };
    os::catch_termination();
    let Report { out, into } = run(&plan)?;
    let usage = os::usage();
    let (sent, got) = match args.side {
        Side::Plant => ("sensor samples", "commands"),
        Side::Controller => ("commands", "sensor samples"),
    };
    wire::say!(
        "pdp-bridge: {} side: {} {sent} out, {} {got} in ({} stale, {} refused); cpu {:.3} s over {:.2} s",
        args.side.name(),
        out.messages,
        into.messages,
        into.stale,
        into.refused,
        usage.cpu_s,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
