//! Command-line flags, validated into typed values as they are parsed.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Design and exact analysis of position and delayed position (PDP) feedback
/// for `M q'' + C q' + K q = B u` (Liu & Hu 2008), and the LQR baseline.
#[derive(Debug, Parser)]
#[command(name = "pdp-design", version, about)]
pub struct Cli {
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text, global = true)]
    pub format: Format,
    #[command(subcommand)]
    pub command: Command,
}

/// Output format of every command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// For people.
    Text,
    /// For machines.
    Json,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Linearize a plant file at the upright equilibrium: M, C, K, B.
    Linearize(LinearizeArgs),
    /// PDP design for a fully actuated plant by modal decoupling (§3.1).
    Fully(FullyArgs),
    /// Roots and stability of one mode m s^2 + c s + (k - kp) - kdp e^(-s tau) = 0.
    Mode(ModeArgs),
    /// The stability chart of one mode on the (kp, kdp) plane (Fig. 1).
    Chart(ChartArgs),
    /// Nonlinear check: the plant's nonlinear model under controller files.
    Simulate(SimulateArgs),
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    /// Controller file(s) from pdp-design (repeat to compare).
    #[arg(long, required = true)]
    pub controller: Vec<PathBuf>,
    /// Sample rate, Hz (the delay must be a whole number of ticks).
    #[arg(long, value_parser = positive, default_value_t = 1000.0)]
    pub rate: f64,
    /// Duration, s.
    #[arg(long, value_parser = positive, default_value_t = 5.0)]
    pub duration: f64,
    /// Initial positions q1,q2,... (at rest, constant history).
    #[arg(long, value_parser = finite_list, allow_hyphen_values = true)]
    pub initial: List,
    /// Picture of the responses (.svg).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct LinearizeArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
}

#[derive(Debug, Args)]
pub struct FullyArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    /// Delay tau, s.
    #[arg(long, value_parser = positive)]
    pub tau: f64,
    /// Modal position gains kp_j, one per mode (modes in ascending |k/m|);
    /// omit both lists for the fastest-decay gains.
    #[arg(long, value_parser = finite_list, allow_hyphen_values = true, requires = "modal_kdp")]
    pub modal_kp: Option<List>,
    /// Modal delayed position gains kdp_j.
    #[arg(long, value_parser = finite_list, allow_hyphen_values = true, requires = "modal_kp")]
    pub modal_kdp: Option<List>,
    /// Write the design as a controller file (canonical law u = -P q - D q(t - tau)).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ModeArgs {
    /// Modal mass m (> 0).
    #[arg(long, value_parser = positive, default_value_t = 1.0)]
    pub mass: f64,
    /// Modal stiffness k.
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub stiffness: f64,
    /// Modal damping c.
    #[arg(long, value_parser = finite, allow_hyphen_values = true, default_value_t = 0.0)]
    pub damping: f64,
    /// Position gain kp (§3.1: v = kp y + kdp y(t - tau)).
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub kp: f64,
    /// Delayed position gain kdp.
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub kdp: f64,
    /// Delay tau, s.
    #[arg(long, value_parser = positive)]
    pub tau: f64,
    /// List the roots within this distance of the rightmost (default 3 / tau).
    #[arg(long, value_parser = positive)]
    pub window: Option<f64>,
}

#[derive(Debug, Args)]
pub struct ChartArgs {
    /// Modal mass m (> 0).
    #[arg(long, value_parser = positive, default_value_t = 1.0)]
    pub mass: f64,
    /// Modal stiffness k.
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub stiffness: f64,
    /// Modal damping c.
    #[arg(long, value_parser = finite, allow_hyphen_values = true, default_value_t = 0.0)]
    pub damping: f64,
    /// Delay tau, s.
    #[arg(long, value_parser = positive)]
    pub tau: f64,
    /// kp axis, A:B (default: the first three stability triangles).
    #[arg(long, value_parser = range, allow_hyphen_values = true)]
    pub kp_range: Option<(f64, f64)>,
    /// kdp axis, C:D.
    #[arg(long, value_parser = range, allow_hyphen_values = true)]
    pub kdp_range: Option<(f64, f64)>,
    /// Grid points per axis.
    #[arg(long, default_value_t = 101, value_parser = clap::value_parser!(u32).range(4..=1000))]
    pub resolution: u32,
    /// A design (kp,kdp) to mark on the chart.
    #[arg(long, value_parser = pair, allow_hyphen_values = true)]
    pub mark: Option<(f64, f64)>,
    /// Output picture (.svg); the grid is also written beside it as .json.
    #[arg(long)]
    pub out: PathBuf,
}

fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() { Ok(v) } else { Err(format!("'{s}' is not a finite number")) }
}

fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 { Ok(v) } else { Err(format!("must be > 0, got {v}")) }
}

/// A comma-separated list of finite numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct List(pub Vec<f64>);

fn finite_list(s: &str) -> Result<List, String> {
    s.split(',').map(finite).collect::<Result<_, _>>().map(List)
}

fn pair(s: &str) -> Result<(f64, f64), String> {
    match finite_list(s)?.0.as_slice() {
        [a, b] => Ok((*a, *b)),
        _ => Err(format!("'{s}' is not a pair A,B")),
    }
}

fn range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s.split_once(':').ok_or_else(|| format!("'{s}' is not a range A:B"))?;
    let (a, b) = (finite(a)?, finite(b)?);
    if a < b { Ok((a, b)) } else { Err(format!("range '{s}' must have A < B")) }
}
