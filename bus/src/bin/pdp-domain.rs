//! `pdp-domain`: what a bus domain has on disk, and removing it after a run.
//!
//! - `pdp-domain files --domain D`: lists the domain's files; exit 0.
//! - `pdp-domain clean --domain D`: removes what ended processes left,
//!   including the management segment iceoryx2 keeps by design; refuses
//!   while a process of the domain runs; exit 1 if anything remains.

use std::process::ExitCode;

use bus::Domain;
use bus::cleanup::{files_of, remove_leftovers};
use wire::cli::{Failure, finish};

/// A bus domain's files.
#[derive(Debug, clap::Parser)]
#[command(version)]
struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Debug, clap::Subcommand)]
enum Action {
    /// List the domain's files under /dev/shm and /tmp/iceoryx2.
    Files {
        /// The domain.
        #[arg(long)]
        domain: String,
    },
    /// Remove what ended processes of the domain left behind.
    Clean {
        /// The domain.
        #[arg(long)]
        domain: String,
    },
}

fn main() -> ExitCode {
    match wire::cli::parse::<Args>("pdp-domain") {
        Ok(args) => finish("pdp-domain", run(&args)),
        Err(code) => code,
    }
}

fn run(args: &Args) -> Result<(), Failure> {
    match &args.action {
        Action::Files { domain } => {
            for f in files_of(&Domain::new(domain).map_err(Failure::Input)?) {
                println!("{}", f.display());
            }
            Ok(())
        }
        Action::Clean { domain } => {
            let remaining = remove_leftovers(&Domain::new(domain).map_err(Failure::Input)?).map_err(Failure::failed)?;
            if remaining.is_empty() {
                return Ok(());
            }
            let list: Vec<String> = remaining.iter().map(|p| p.display().to_string()).collect();
            Err(Failure::failed(format!("domain {domain:?}: left on disk: {}", list.join(", "))))
        }
    }
}
