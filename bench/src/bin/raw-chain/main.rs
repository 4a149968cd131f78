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
mod phases;
mod source;

use std::process::ExitCode;
use std::time::Instant;

use bus::args::BusArgs;
use bus::message::{Header, Owned, OwnedCommand, StateHeader, StateSample};
use bus::port::{COMMAND, MEASUREMENT, SENSOR};
use bus::relay::{Silence, closing_line, relay};
use bus::{Bus, Inlet, Outlet, os};
use clap::{Parser, Subcommand, ValueEnum};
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
    Forward(RelayArgs),
    /// Answers each sample with a zero command (controller-proc's place).
    Answer(RelayArgs),
    /// The operating system's floor: the same three hops, paced and timed
    /// as `source` does, over futex words in shared memory between this
    /// process and two forked children, without iceoryx2.
    Floor(source::SourceArgs),
}

/// The relays' options.
#[derive(Debug, clap::Args)]
struct RelayArgs {
    /// Time the phases of each hop and print them at the end
    /// ([`phases`]).
    #[arg(long)]
    phases: bool,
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
    let relay_cpus = match &cli.role {
        Role::Floor(args) => floor::relay_cpus(args)?,
        _ => None,
    };
    let domain = cli.bus.domain()?;
    let silence = cli.bus.silence()?;
    os::catch_termination();
    let start = Instant::now();
    match &cli.role {
        Role::Source(args) => source::run(args, &domain, silence.startup),
        Role::Floor(args) => floor::run(args, relay_cpus),
        Role::Forward(relay_args) => {
            let bus = Bus::join(&domain, "raw-forward").map_err(Failure::failed)?;
            let input = bus.latest(MEASUREMENT).map_err(Failure::failed)?;
            let output = bus.outlet(SENSOR, 2 * DOF).map_err(Failure::failed)?;
            let forward = |s: &StateSample<'_>, out: &mut Owned<StateHeader>| {
                out.copy_from(s);
                out.stamps.noise_publish_ns = os::monotonic_ns();
            };
            let upstream: Upstream = |s| s.stamps.plant_publish_ns;
            let ends = (&input, &output, upstream);
            serve(("raw-forward", &bus, relay_args, start), ends, silence, forward)
        }
        Role::Answer(relay_args) => {
            let bus = Bus::join(&domain, "raw-answer").map_err(Failure::failed)?;
            let input = bus.latest(SENSOR).map_err(Failure::failed)?;
            let output = bus.outlet(COMMAND, 1).map_err(Failure::failed)?;
            let answer = |s: &StateSample<'_>, c: &mut OwnedCommand| {
                c.values.resize(1, 0.0);
                c.answer(s, |u| u.fill(0.0));
                c.stamps.command_publish_ns = os::monotonic_ns();
            };
            let upstream: Upstream = |s| s.stamps.noise_publish_ns;
            let ends = (&input, &output, upstream);
            serve(("raw-answer", &bus, relay_args, start), ends, silence, answer)
        }
    }
}

/// The raw chain's plant size: the cart's (2 coordinates, 1 input).
const DOF: usize = 2;

/// Reads the upstream's publish stamp off a sample.
type Upstream = fn(&StateSample<'_>) -> u64;

/// A relay of the chain: the stack's relay loop, or the probe's with
/// `--phases` (the third end reads the upstream's stamp off a sample).
fn serve<H: Header>(
    (name, bus, args, start): (&str, &Bus, &RelayArgs, Instant),
    (input, output, upstream): (&Inlet<StateHeader>, &Outlet<H>, Upstream),
    silence: Silence,
    mut step: impl FnMut(&StateSample<'_>, &mut Owned<H>),
) -> Result<(), Failure> {
    if args.phases {
        let phases = phases::relay(input, output, silence.running, upstream, step).map_err(Failure::failed)?;
        wire::say!("{}", phases.line(name));
    } else {
        let relayed = relay((bus, SOURCE), input, output, silence, |s: &StateSample<'_>, out: &mut Owned<H>| {
            step(s, out);
            true
        })
        .map_err(Failure::failed)?;
        wire::say!("{}", closing_line(name, &relayed, start.elapsed()));
    }
    Ok(())
}
