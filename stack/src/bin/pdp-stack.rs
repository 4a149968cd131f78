//! `pdp-stack`: runs, checks and draws stack files (`stacks/*.toml`), and
//! lists the domains running on this machine. See `--help`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use pdp_stack::check::{Stack, check};
use pdp_stack::file::{PlacementSection, load};
use pdp_stack::hosts::{self, Host};
use pdp_stack::placement::{Placement, Role};
use pdp_stack::{graph, ps, supervise};
use wire::cli::{Failure, finish};

/// The launcher of the PDP control stack.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    #[command(subcommand)]
    command: Action,
}

/// A stack file and its overrides.
#[derive(Debug, clap::Args)]
struct Source {
    /// The stack file (stacks/*.toml; fields in stacks/README.md).
    file: PathBuf,
    /// Override one field by its dotted path: `run.mode=lockstep`,
    /// `plant.initial=[0.1,0]`, `placement.cpus=0` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// A stack across two hosts (`[hosts]`): the side this computer runs,
    /// `plant` or `controller`.
    #[arg(long, value_name = "SIDE")]
    host: Option<String>,
}

#[derive(Debug, Subcommand)]
enum Action {
    /// Check a stack and run it; Ctrl-C stops it in order.
    Run {
        #[command(flatten)]
        source: Source,
        /// Write the run summary here (`output.summary`).
        #[arg(long, value_name = "FILE")]
        summary: Option<PathBuf>,
        /// Record: save:FILE.rrd, stream:FILE.rrd, connect[:URL], spawn or
        /// none (`output.record`).
        #[arg(long, value_name = "SINK")]
        record: Option<String>,
        /// The folder of the stack's programs (default: $PDP_BIN, else
        /// pdp-stack's own folder).
        #[arg(long, value_name = "DIR")]
        bin: Option<PathBuf>,
    },
    /// Check stack files: every file they name, their sizes, ranges, domain
    /// and CPUs; nothing starts.
    Check {
        /// The stack files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Override fields, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Check one side of a stack across two hosts (default: both).
        #[arg(long, value_name = "SIDE")]
        host: Option<String>,
    },
    /// Print a stack's processes and the services between them.
    Graph {
        #[command(flatten)]
        source: Source,
        /// Graphviz DOT instead of text (`| dot -Tsvg > stack.svg`).
        #[arg(long)]
        dot: bool,
    },
    /// Print the CPUs and time slice of each process under a placement
    /// preset (none, one, split; default one), one `ROLE CPUS SLICE_US`
    /// line each (`-`: unpinned, the kernel's slice): what a stack gets,
    /// for scripts that start processes themselves.
    Placement {
        /// The preset.
        #[arg(default_value = "one")]
        preset: String,
        /// The slices (`placement.slices`): chain or kernel.
        #[arg(long, default_value = "chain", value_name = "NAME")]
        slices: String,
    },
    /// List the domains on this machine and their processes.
    Ps {
        /// Remove the files of domains with no live process.
        #[arg(long)]
        clean: bool,
    },
}

fn main() -> ExitCode {
    let args = match wire::cli::parse::<Args>("pdp-stack") {
        Ok(args) => args,
        Err(code) => return code,
    };
    match act(args.command) {
        Ok(code) => ExitCode::from(u8::try_from(code).unwrap_or(1)),
        Err(e) => finish("pdp-stack", Err(e)),
    }
}

/// The stack of `file`, as the computer of `host` runs it.
fn checked(file: &Path, sets: &[String], host: Option<&str>) -> Result<Stack, Failure> {
    let stack = check(load(file, sets)?)?;
    hosts::on_host(stack, host.map(Host::parse).transpose()?)
}

fn act(action: Action) -> Result<i32, Failure> {
    match action {
        Action::Run { source, summary, record, bin } => {
            // First, so that a Ctrl-C from here on stops the run in order.
            let signals = supervise::Signals::take()
                .map_err(|e| Failure::failed(format!("cannot take SIGINT and SIGTERM: {e}")))?;
            let mut sets = source.sets;
            sets.extend(summary.map(|s| format!("output.summary={}", s.display())));
            sets.extend(record.map(|r| format!("output.record={r}")));
            let stack = checked(&source.file, &sets, source.host.as_deref())?;
            supervise::run(&stack, &bin_dir(bin)?, &signals)
        }
        Action::Check { files, sets, host } => {
            for file in &files {
                let mut stack = check(load(file, &sets)?)?;
                let mut across = String::new();
                match (&stack.file.stack.hosts, &host) {
                    (Some(h), None) => {
                        let (plant, controller) = hosts::addresses(&file.display().to_string(), h)?;
                        across = format!("; across hosts: plant {plant}, controller {controller}");
                    }
                    _ => stack = hosts::on_host(stack, host.as_deref().map(Host::parse).transpose()?)?,
                }
                let s = &stack.file.stack;
                println!(
                    "{}: ok: {} processes in domain {}, {} at {} Hz for {} s; plant {} coordinates, {}; controller {}{}",
                    file.display(),
                    stack.processes.len(),
                    stack.domain.name(),
                    s.run.mode.name(),
                    s.run.rate_hz,
                    s.run.duration_s,
                    stack.coordinates.len(),
                    graph::count(stack.inputs, "input"),
                    stack.taps.map_or("without delay line".to_owned(), |n| format!("with a {n}-tick delay line")),
                    across,
                );
            }
            Ok(0)
        }
        Action::Graph { source, dot } => {
            let stack = checked(&source.file, &source.sets, source.host.as_deref())?;
            print!("{}", if dot { graph::dot(&stack) } else { graph::text(&stack) });
            Ok(0)
        }
        Action::Placement { preset, slices } => {
            let section =
                PlacementSection { preset: Some(preset), slices: Some(slices), ..PlacementSection::default() };
            let placement =
                Placement::of(&section).map_err(|(field, why)| Failure::input(format!("{field}: {why}")))?;
            for role in [Role::Plant, Role::Controller, Role::Noise, Role::Recorder] {
                let slice = placement.slice_us(role).map_or("-".to_owned(), |us| us.to_string());
                println!("{} {} {slice}", role.name(), placement.cpus(role).as_deref().unwrap_or("-"));
            }
            Ok(0)
        }
        Action::Ps { clean } => {
            let found = ps::domains();
            print!("{}", ps::listing(&found));
            if clean {
                for d in found.iter().filter(|d| d.is_stale()) {
                    let domain = bus::Domain::new(&d.name).map_err(Failure::Input)?;
                    let left = bus::cleanup::remove_leftovers(&domain).map_err(Failure::failed)?;
                    println!(
                        "domain {}: removed {} files, {} left",
                        d.name,
                        d.files - left.len().min(d.files),
                        left.len()
                    );
                }
            }
            Ok(0)
        }
    }
}

/// Where the stack's programs are.
fn bin_dir(flag: Option<PathBuf>) -> Result<PathBuf, Failure> {
    if let Some(dir) = flag.or_else(|| std::env::var_os("PDP_BIN").map(PathBuf::from)) {
        return Ok(dir);
    }
    let exe = std::env::current_exe().map_err(|e| Failure::failed(format!("where is pdp-stack: {e}")))?;
    Ok(exe.parent().map(Path::to_owned).unwrap_or_default())
}
