//! `raw-chain`: the floor under the stack's loop latency. Three processes
//! pass the stack's own messages round the stack's own topics, with the same
//! publish-then-notify wake-ups and the same relay loop, and do no control
//! work: `source` is the clock (absolute deadlines, like plant-proc in wall
//! mode, or lockstep), `forward` stands for noise-proc (the sample copied
//! on), `answer` for controller-proc (a zero command). The source measures
//! what plant-proc measures: the time from publishing a sample to the
//! command's publish stamp, wake lateness and deadline misses, and writes a
//! summary (`--summary`). `raw-chain floor` is the same chain with no
//! iceoryx2 at all (futexes in shared memory): the operating system's
//! floor. `scripts/bench-latency.sh` runs both beside the stack.

mod floor;
mod source;

use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use wire::bus::args::BusArgs;
use wire::bus::message::{Command, StateSample};
use wire::bus::port::{COMMAND, MEASUREMENT, SENSOR};
use wire::bus::relay::{closing_line, relay};
use wire::bus::{Bus, os};
use wire::cli::{Failure, finish};

/// The raw iceoryx2 three-hop chain: the stack's messages and wake-ups,
/// without the control work.
#[derive(Debug, Parser)]
#[command(name = "raw-chain", version)]
struct Cli {
    #[command(subcommand)]
    role: Role,
    #[command(flatten)]
    bus: BusArgs,
}

#[derive(Debug, Subcommand)]
enum Role {
    /// The clock: publishes a sample every tick and times the answers.
    Source(source::SourceArgs),
    /// Copies each sample on (noise-proc's place).
    Forward,
    /// Answers each sample with a zero command (controller-proc's place).
    Answer,
    /// The operating system's floor: the same three hops, paced and timed
    /// as `source` does, over futex words in shared memory between this
    /// process and two forked children, without iceoryx2.
    Floor(source::SourceArgs),
}

/// How the source paces the chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Pace {
    /// Absolute deadlines at the rate.
    Wall,
    /// The next sample as soon as the command is back.
    Lockstep,
}

fn main() -> ExitCode {
    match wire::cli::parse::<Cli>("raw-chain") {
        Ok(cli) => finish("raw-chain", run(&cli)),
        Err(code) => code,
    }
}

/// The node name of `source`, the chain's clock (the relays watch it).
pub const SOURCE: &str = "raw-source";

fn run(cli: &Cli) -> Result<(), Failure> {
    let domain = cli.bus.domain()?;
    let silence = cli.bus.silence()?;
    os::catch_termination();
    let start = Instant::now();
    match &cli.role {
        Role::Source(args) => source::run(args, &domain, silence.startup),
        Role::Floor(args) => floor::run(args),
        Role::Forward => {
            let bus = Bus::join(&domain, "raw-forward").map_err(Failure::failed)?;
            let input = bus.inlet(MEASUREMENT, 16).map_err(Failure::failed)?;
            let output = bus.outlet(SENSOR).map_err(Failure::failed)?;
            let relayed = relay((&bus, SOURCE), &input, &output, silence, |s: &StateSample| {
                let mut out = *s;
                out.stamps.noise_publish_ns = os::monotonic_ns();
                Some(out)
            })
            .map_err(Failure::failed)?;
            wire::say!("{}", closing_line("raw-forward", &relayed, start.elapsed()));
            Ok(())
        }
        Role::Answer => {
            let bus = Bus::join(&domain, "raw-answer").map_err(Failure::failed)?;
            let input = bus.inlet(SENSOR, 16).map_err(Failure::failed)?;
            let output = bus.outlet(COMMAND).map_err(Failure::failed)?;
            let relayed = relay((&bus, SOURCE), &input, &output, silence, |s: &StateSample| {
                let mut c = Command::answering(s, &[0.0]);
                c.stamps.command_publish_ns = os::monotonic_ns();
                Some(c)
            })
            .map_err(Failure::failed)?;
            wire::say!("{}", closing_line("raw-answer", &relayed, start.elapsed()));
            Ok(())
        }
    }
}
