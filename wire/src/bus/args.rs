//! The flags every process of the stack shares.

use std::time::Duration;

use super::relay::Silence;
use super::{DEFAULT_DOMAIN, Domain};
use crate::cli::Failure;

/// `--domain` and the silence limits.
#[derive(Debug, Clone, clap::Args)]
pub struct BusArgs {
    /// The bus domain: processes see only their own domain's topics
    /// (letters, digits and '-').
    #[arg(long, default_value = DEFAULT_DOMAIN)]
    pub domain: String,
    /// Seconds to wait for the rest of the set at start-up.
    #[arg(long, default_value_t = 30.0, value_name = "S")]
    pub startup_timeout: f64,
    /// Seconds the input may stay silent once running.
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub silence_timeout: f64,
}

impl BusArgs {
    /// The validated domain.
    pub fn domain(&self) -> Result<Domain, Failure> {
        Domain::new(&self.domain).map_err(Failure::Input)
    }

    /// The validated silence limits.
    pub fn silence(&self) -> Result<Silence, Failure> {
        Ok(Silence {
            startup: seconds("--startup-timeout", self.startup_timeout)?,
            running: seconds("--silence-timeout", self.silence_timeout)?,
        })
    }
}

/// A positive, finite number of seconds given to `flag`.
pub fn seconds(flag: &str, s: f64) -> Result<Duration, Failure> {
    if !(s > 0.0) || !s.is_finite() {
        return Err(Failure::input(format!("{flag} {s}: must be a positive number of seconds")));
    }
    Ok(Duration::from_secs_f64(s))
}
