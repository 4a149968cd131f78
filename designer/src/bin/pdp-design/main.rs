//! `pdp-design`: design and analysis of position and delayed position (PDP)
//! feedback after Liu & Hu (2008). See `pdp-design --help`.
//!
//! `main` parses the flags, runs one command and turns its error into one
//! line and an exit status: 2 for bad input, 1 for a failed computation.

mod args;
mod chart;
mod error;
mod fully;
mod inputs;
mod linearize;
mod loop_args;
mod loops;
mod lqr;
mod mode;
mod noise;
mod output;
mod pareto;
mod region;
mod roots;
mod sampled;
mod simulate;
mod sweep;
mod under;
mod weights;

use std::process::ExitCode;

use crate::args::{Cli, Command};
use crate::error::CliError;

fn main() -> ExitCode {
    let cli: Cli = match wire::cli::parse("pdp-design") {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pdp-design: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn run(cli: &Cli) -> Result<(), CliError> {
    if cli.format == args::Format::Csv && !matches!(cli.command, Command::Sweep(_)) {
        return Err(CliError::input("--format csv: only `sweep` writes CSV"));
    }
    match &cli.command {
        Command::Linearize(a) => linearize::run(a, cli.format),
        Command::Fully(a) => fully::run(a, cli.format),
        Command::Mode(a) => mode::run(a, cli.format),
        Command::Chart(a) => chart::run(a, cli.format),
        Command::Simulate(a) => simulate::run(a, cli.format),
        Command::Under(a) => under::run(a, cli.format),
        Command::Sweep(a) => sweep::run(a, cli.format),
        Command::Roots(a) => roots::run(a, cli.format),
        Command::Region(a) => region::run(a, cli.format),
        Command::Lqr(a) => lqr::run(a, cli.format),
        Command::Noise(a) => noise::run(a, cli.format),
        Command::Sampled(a) => sampled::run(a, cli.format),
        Command::Pareto(a) => pareto::run(a, cli.format),
    }
}
