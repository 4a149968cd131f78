//! The flags of the commands on the sampled loop the stack runs: `noise`,
//! `sampled`, and the position-only estimators of `lqr`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::args::{non_negative, positive};

/// Where a plain LQR controller's velocities come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VelocityArg {
    /// A (noisy) velocity sensor.
    Sensor,
    /// Backward differences of the noisy positions over one tick.
    Difference,
}

impl VelocityArg {
    /// As the designer's library has it.
    pub fn source(self) -> designer::sampled::VelocitySource {
        match self {
            Self::Sensor => designer::sampled::VelocitySource::Sensor,
            Self::Difference => designer::sampled::VelocitySource::Difference,
        }
    }
}

/// How `noise` computes the covariance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NoiseMethod {
    /// The exact sampled loop (zero-order hold, the law at the tick rate,
    /// one noise sample per tick): a discrete Lyapunov equation.
    Sampled,
    /// The frequency integral of the continuous loop with the hold as half
    /// a tick of delay (any noise sample time; PDP and plain LQR only).
    Frequency,
}

#[derive(Debug, Args)]
pub struct NoiseArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    /// Controller file(s) from pdp-design (repeat to compare).
    #[arg(long, required = true)]
    pub controller: Vec<PathBuf>,
    /// Noise power (PSD height) on each measured position, rad^2 s.
    #[arg(long, value_parser = non_negative)]
    pub position_noise_power: f64,
    /// Noise power on each measured velocity, (rad/s)^2 s.
    #[arg(long, value_parser = non_negative, default_value_t = 0.0)]
    pub velocity_noise_power: f64,
    /// Each noise sample is held this long, s (default: one tick; the
    /// sampled method takes only that).
    #[arg(long, value_parser = positive)]
    pub sample_time: Option<f64>,
    /// Controller rate, Hz: commands are held one tick of 1/rate.
    #[arg(long, value_parser = positive, default_value_t = 1000.0)]
    pub rate: f64,
    /// Where a plain LQR's velocities come from.
    #[arg(long, value_enum, default_value_t = VelocityArg::Sensor)]
    pub velocity: VelocityArg,
    #[command(flatten)]
    pub timing: TimingArgs,
    /// The method.
    #[arg(long, value_enum, default_value_t = NoiseMethod::Sampled)]
    pub method: NoiseMethod,
}

/// When the loop's commands arrive.
#[derive(Debug, Args)]
pub struct TimingArgs {
    /// Latency from sampling to the command's arrival, s (less than a tick
    /// for the sampled method; added to the hold's half tick for frequency).
    #[arg(long, value_parser = non_negative)]
    pub latency: Option<f64>,
    /// Probability that a tick's command misses its tick (the plant holds
    /// its input through that tick), independently from tick to tick: the
    /// jump-linear second moment (sampled method).
    #[arg(long, value_parser = non_negative)]
    pub miss_probability: Option<f64>,
    /// A timing model file (`pdp-timing fit`): its latency distribution and
    /// misses, as a jump-linear system (its stalls are not modelled).
    #[arg(long, value_name = "FILE")]
    pub timing_model: Option<PathBuf>,
    /// The timing model scaled by this factor (latencies, miss probability).
    #[arg(long, value_parser = non_negative, default_value_t = 1.0)]
    pub timing_scale: f64,
}

#[derive(Debug, Args)]
pub struct SampledArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    /// Controller file(s) (repeat to compare).
    #[arg(long, required = true)]
    pub controller: Vec<PathBuf>,
    /// Tick rate, Hz.
    #[arg(long, value_parser = positive, default_value_t = 1000.0)]
    pub rate: f64,
    /// Latency from sampling to the command's arrival, s (less than a tick).
    #[arg(long, value_parser = non_negative, default_value_t = 0.0)]
    pub latency: f64,
    /// Where a plain LQR's velocities come from.
    #[arg(long, value_enum, default_value_t = VelocityArg::Sensor)]
    pub velocity: VelocityArg,
    /// Also the lowest rate at which the sampled loop is still stable.
    #[arg(long)]
    pub min_rate: bool,
}

/// The state an LQR gain acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorArg {
    /// The sensor's `[q; q']`.
    Sensor,
    /// A first-order filtered derivative of the positions.
    Filtered,
    /// A steady-state discrete Kalman filter of the positions (LQG).
    Kalman,
}

/// The design of a position-only estimator (`lqr --estimator`).
#[derive(Debug, Args)]
pub struct EstimatorArgs {
    /// The state the gain acts on.
    #[arg(long, value_enum, default_value_t = EstimatorArg::Sensor)]
    pub estimator: EstimatorArg,
    /// The tick rate the estimator runs at, Hz.
    #[arg(long, value_parser = positive, default_value_t = 1000.0)]
    pub rate: f64,
    /// The position noise power the estimator is designed for, rad^2 s
    /// (each sample held one tick).
    #[arg(long, value_parser = positive, default_value_t = 1e-10)]
    pub position_noise_power: f64,
    /// `--estimator filtered`: the filter's time constant, s, or `auto`
    /// (the default: the one with the least predicted angle RMS).
    #[arg(long, value_parser = knob)]
    pub filter_time_constant: Option<Knob>,
    /// `--estimator kalman`: the process noise power on each input, or
    /// `auto` (the default: the one with the least predicted angle RMS).
    #[arg(long, value_parser = knob)]
    pub process_noise_power: Option<Knob>,
    /// The timing the tuning assumes (default: every command at the start of its tick).
    #[command(flatten)]
    pub timing: TimingArgs,
}

/// A design knob: a value, or `auto`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Knob {
    /// This value.
    Value(f64),
    /// Chosen by the least predicted angle RMS.
    Auto,
}

fn knob(s: &str) -> Result<Knob, String> {
    if s == "auto" { Ok(Knob::Auto) } else { positive(s).map(Knob::Value) }
}

#[derive(Debug, Args)]
pub struct ParetoArgs {
    /// Plant file (plants/*.toml).
    #[arg(long)]
    pub plant: PathBuf,
    /// Controller files to mark (PDP, LQR, LQR with an estimator).
    #[arg(long)]
    pub controller: Vec<PathBuf>,
    /// Tick rate, Hz.
    #[arg(long, value_parser = positive, default_value_t = 1000.0)]
    pub rate: f64,
    /// Position noise power, rad^2 s (the RMS scales as its square root).
    #[arg(long, value_parser = positive, default_value_t = 1e-10)]
    pub position_noise_power: f64,
    /// The noise-optimal PDP's decay margins, 1/s (an under-actuated plant
    /// with a published Kdp and delay only).
    #[arg(long, value_delimiter = ',', default_value = "0.5,1,1.5,2,2.4")]
    pub margins: Vec<f64>,
    #[command(flatten)]
    pub timing: TimingArgs,
    /// The picture (.svg); the points as JSON beside it.
    #[arg(long)]
    pub out: PathBuf,
}
