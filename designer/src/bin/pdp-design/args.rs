//! Command-line flags, validated into typed values as they are parsed.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

pub use crate::loop_args::{EstimatorArgs, NoiseArgs, ParetoArgs, SampledArgs};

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
    /// A table (`sweep` only).
    Csv,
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
    /// PDP design for an under-actuated plant: LQR-based position feedback,
    /// eigenvalue sensitivities, critical delays, the delay (§3.2).
    Under(UnderArgs),
    /// The rightmost root as the delay varies (Fig. 6).
    Sweep(SweepArgs),
    /// The rightmost roots and verdict of any controller file on a plant.
    Roots(RootsArgs),
    /// The feasible region of Eq. (36) on the (kdp1, kdp2) plane (Fig. 5).
    Region(RegionArgs),
    /// The LQR baseline controller (Eq. 57), u = -K [q; q'].
    Lqr(LqrArgs),
    /// Predicted steady-state RMS of a loop under band-limited sensor noise
    /// (the exact sampled loop, or the frequency integral of H S H*).
    Noise(NoiseArgs),
    /// The exact sampled loop the stack runs: spectral radius, decay rate,
    /// the lowest stable rate.
    Sampled(SampledArgs),
    /// Decay rate against predicted angle RMS for the noise-optimal PDP and
    /// the position-only LQR families.
    Pareto(ParetoArgs),
}

/// Step 1's weights: Q = q I (or diag of 2n values), R = r I (or diag).
#[derive(Debug, Args)]
pub struct Weights {
    /// State weight: one value (times I) or 2n diagonal values.
    #[arg(long, value_parser = finite_list)]
    pub q: Option<List>,
    /// Input weight: one value (times I) or m diagonal values.
    #[arg(long, value_parser = finite_list)]
    pub r: Option<List>,
}

/// What `under --optimize` minimizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Objective {
    /// The spectral abscissa (the fastest decay).
    Decay,
    /// The predicted angle mean square under position noise, with a decay margin.
    Noise,
}

/// A delay, or `auto`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TauArg {
    /// This delay, s.
    Value(f64),
    /// Choose it.
    Auto,
}

#[derive(Debug, Args)]
pub struct UnderArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    #[command(flatten)]
    pub weights: Weights,
    /// Delayed gain Kdp, row-major (m x n); default: the plant file's published one.
    #[arg(long, value_parser = finite_list, allow_hyphen_values = true)]
    pub kdp: Option<List>,
    /// Delay tau, s, or `auto` (the best delay of the first stable interval).
    #[arg(long, value_parser = tau_arg, default_value = "auto")]
    pub tau: TauArg,
    /// Largest delay searched for critical delays, s.
    #[arg(long, value_parser = positive, default_value_t = 1.0)]
    pub tau_max: f64,
    /// Also choose Kdp (inside the feasible cone) and tau together, and
    /// print it beside the given design: for the fastest decay (`decay`, the
    /// default), or for the least predicted angle RMS under position noise
    /// with a decay margin (`noise`).
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "decay")]
    pub optimize: Option<Objective>,
    /// `--optimize noise`: the position noise power, rad^2 s (each sample
    /// held one tick; the design does not depend on it, the RMS printed does).
    #[arg(long, value_parser = positive, default_value_t = 1e-10)]
    pub position_noise_power: f64,
    /// `--optimize noise`: the spectral abscissa must stay at most -MARGIN, 1/s.
    #[arg(long, value_parser = positive, default_value_t = 1.0)]
    pub decay_margin: f64,
    /// Sample rate the controller will run at, Hz: a chosen delay is rounded
    /// to a whole number of ticks (the delay line holds exactly tau * rate samples).
    #[arg(long, value_parser = positive, default_value_t = 1000.0)]
    pub tick_rate: f64,
    /// Write the design (the optimized one with --optimize) as a controller file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    #[command(flatten)]
    pub weights: Weights,
    /// Delayed gain Kdp, row-major; repeat to draw several loci.
    #[arg(long, value_parser = finite_list, allow_hyphen_values = true, required = true)]
    pub kdp: Vec<List>,
    /// Position gain Kp, row-major (default: step 1, Eq. 59).
    #[arg(long, value_parser = finite_list, allow_hyphen_values = true)]
    pub kp: Option<List>,
    /// Largest delay, s.
    #[arg(long, value_parser = positive)]
    pub tau_max: f64,
    /// Points from tau = 0 to tau_max.
    #[arg(long, default_value_t = 301, value_parser = clap::value_parser!(u32).range(2..=100000))]
    pub points: u32,
    /// Picture (.svg).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct RootsArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    /// Controller file (PDP or LQR).
    #[arg(long)]
    pub controller: PathBuf,
    /// List the roots within this distance of the rightmost.
    #[arg(long, value_parser = positive, default_value_t = 5.0)]
    pub window: f64,
    /// `exact` (collocation + Newton), or `pade:N`: e^(-s tau) replaced by
    /// its [N/N] Padé approximant, cheaper and APPROXIMATE (spurious roots).
    #[arg(long, value_parser = method, default_value = "exact")]
    pub method: Method,
    /// The tick rate of a controller with an estimator (its loop is
    /// sampled: the spectral radius of the exact sampled loop); a Kalman
    /// filter's own rate by default.
    #[arg(long, value_parser = positive)]
    pub rate: Option<f64>,
}

/// How `roots` computes the spectrum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Exact.
    Exact,
    /// Padé of this order.
    Pade(usize),
}

fn method(s: &str) -> Result<Method, String> {
    match s.split_once(':') {
        None if s == "exact" => Ok(Method::Exact),
        Some(("pade", n)) => match n.parse::<usize>() {
            Ok(n) if (1..=20).contains(&n) => Ok(Method::Pade(n)),
            _ => Err(format!("'{n}': the Padé order must be 1 to 20")),
        },
        _ => Err(format!("'{s}': use exact or pade:N")),
    }
}

#[derive(Debug, Args)]
pub struct RegionArgs {
    /// Plant file (plants/*.toml) with m n = 2 (Kdp has two entries).
    #[arg(long)]
    pub plant: PathBuf,
    #[command(flatten)]
    pub weights: Weights,
    /// A Kdp to mark (default: the plant file's published one).
    #[arg(long, value_parser = pair, allow_hyphen_values = true)]
    pub mark: Option<(f64, f64)>,
    /// Half-width of both axes (default: 2.5 times the mark, or 30).
    #[arg(long, value_parser = positive)]
    pub extent: Option<f64>,
    /// Picture (.svg).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct LqrArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    #[command(flatten)]
    pub weights: Weights,
    #[command(flatten)]
    pub estimator: EstimatorArgs,
    /// Controller file to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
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

pub(crate) fn non_negative(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v >= 0.0 { Ok(v) } else { Err(format!("must be >= 0, got {v}")) }
}

pub(crate) fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 { Ok(v) } else { Err(format!("must be > 0, got {v}")) }
}

/// A comma-separated list of finite numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct List(pub Vec<f64>);

fn finite_list(s: &str) -> Result<List, String> {
    s.split(',').map(finite).collect::<Result<_, _>>().map(List)
}

fn tau_arg(s: &str) -> Result<TauArg, String> {
    if s == "auto" { Ok(TauArg::Auto) } else { positive(s).map(TauArg::Value) }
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
