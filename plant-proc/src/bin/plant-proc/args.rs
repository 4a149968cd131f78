//! The flags of `plant-proc`, and their validation (one line per problem,
//! naming the flag or the file).

use std::path::PathBuf;

use bus::args::BusArgs;
use models::Plant;
use plant_proc::timing::{Schedule, TimingTrace};
use wire::PlantFile;
use wire::cli::Failure;

/// How the plant keeps time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Absolute-deadline pacing at the tick rate; commands act from the
    /// instant they arrived; late commands are deadline misses.
    Wall,
    /// Publish tick k, wait for command k, integrate: deterministic, as fast
    /// as the processes go.
    Lockstep,
    /// Lockstep under the timing of a trace (`--replay`): each command from
    /// its recorded arrival, misses and lost samples as recorded.
    Replay,
}

/// `--safe-state`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Safe {
    /// Zero input.
    Zero,
    /// Hold the last input.
    Hold,
}

/// `--after-trip`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum After {
    /// Apply the commands again.
    Resume,
    /// Stay safe to the end of the run.
    Stay,
}

/// The plant simulator and clock master of a stack.
#[derive(Debug, clap::Parser)]
#[command(version)]
pub struct Args {
    /// Plant file (`plants/*.toml`).
    #[arg(long, value_name = "FILE")]
    pub plant: PathBuf,
    /// Ticks per second (must divide 1e9, so a period is whole nanoseconds).
    #[arg(long, value_name = "HZ")]
    pub rate: u32,
    /// Simulated seconds to run.
    #[arg(long, value_name = "S")]
    pub duration: f64,
    /// Wall-clock pacing or lockstep.
    #[arg(long, value_enum)]
    pub mode: Mode,
    /// Initial positions q1,q2,... (velocities start at zero).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, required = true)]
    pub initial: Vec<f64>,
    /// Write the run summary (JSON) here.
    #[arg(long, value_name = "FILE.json")]
    pub summary: Option<PathBuf>,
    /// Write every tick's state and input (CSV) here.
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// Write the timing trace (every tick's arrivals, misses, lateness) here.
    #[arg(long, value_name = "FILE")]
    pub timing_trace: Option<PathBuf>,
    /// `--mode replay`: the timing trace to replay (recorded with
    /// `--timing-trace`, or made by `pdp-timing synth`).
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// Start of the steady-state window, simulated s (default: half the run).
    #[arg(long, value_name = "S")]
    pub window_start: Option<f64>,
    /// RK4 steps per tick.
    #[arg(long, default_value_t = 1)]
    pub substeps: u32,
    /// A name for this run, copied into the summary.
    #[arg(long)]
    pub label: Option<String>,
    /// Try SCHED_FIFO and mlockall (wall mode), and say if refused.
    #[arg(long)]
    pub rt: bool,
    /// Wait for a recorder to subscribe before tick 0.
    #[arg(long)]
    pub wait_for_recorder: bool,
    /// Enter the safe state after this many consecutive ticks without an
    /// on-time command (0: no watchdog).
    #[arg(long, value_name = "TICKS", default_value_t = 20)]
    pub watchdog: u64,
    /// What the safe state applies.
    #[arg(long, value_enum, default_value_t = Safe::Zero)]
    pub safe_state: Safe,
    /// After a trip, once on-time commands return.
    #[arg(long, value_enum, default_value_t = After::Resume)]
    pub after_trip: After,
    /// Clamp every input of a command to [-U, U] (counted and announced);
    /// non-finite commands are always rejected.
    #[arg(long, value_name = "U")]
    pub input_limit: Option<f64>,
    #[command(flatten)]
    pub bus: BusArgs,
}

/// The validated set-up of a run.
#[derive(Debug)]
pub struct Setup {
    pub plant: Plant,
    pub names: Vec<String>,
    pub ticks: u64,
    pub window_s: [f64; 2],
    pub schedule: Schedule,
}

impl Args {
    /// Checks every flag and the plant file.
    pub fn setup(&self) -> Result<Setup, Failure> {
        let file = PlantFile::load(&self.plant)?;
        let plant =
            Plant::try_from_file(&file).map_err(|e| Failure::input(format!("{}: {e}", self.plant.display())))?;
        if self.rate == 0 || 1_000_000_000 % self.rate != 0 {
            return Err(Failure::input(format!("--rate {}: must divide 1e9 (1000, 2000, 500, ...)", self.rate)));
        }
        if !(self.duration > 0.0) || !self.duration.is_finite() {
            return Err(Failure::input(format!("--duration {}: must be a positive number of seconds", self.duration)));
        }
        let ticks = (self.duration * f64::from(self.rate)).round() as u64;
        if ticks == 0 {
            return Err(Failure::input(format!("--duration {}: shorter than one tick", self.duration)));
        }
        if self.initial.len() != plant.dof() {
            return Err(Failure::input(format!(
                "--initial: {} values given but {} has {} coordinates",
                self.initial.len(),
                self.plant.display(),
                plant.dof()
            )));
        }
        if let Some(v) = self.initial.iter().find(|v| !v.is_finite()) {
            return Err(Failure::input(format!("--initial: {v} is not a finite number")));
        }
        if let Some(u) = self.input_limit
            && !(u > 0.0 && u.is_finite())
        {
            return Err(Failure::input(format!("--input-limit {u}: must be a positive number")));
        }
        if self.substeps == 0 {
            return Err(Failure::input("--substeps 0: must be at least 1"));
        }
        let end = ticks as f64 / f64::from(self.rate);
        let start = self.window_start.unwrap_or(end / 2.0);
        if !(start >= 0.0 && start < end) {
            return Err(Failure::input(format!("--window-start {start}: must be in [0, {end}) s")));
        }
        for (flag, path) in
            [("--summary", &self.summary), ("--trace", &self.trace), ("--timing-trace", &self.timing_trace)]
        {
            if let Some(p) = path
                && p.parent().is_some_and(|d| !d.as_os_str().is_empty() && !d.is_dir())
            {
                return Err(Failure::input(format!("{flag} {}: its folder does not exist", p.display())));
            }
        }
        let schedule = self.schedule(ticks)?;
        Ok(Setup { names: plant.coordinates(), plant, ticks, window_s: [start, end], schedule })
    }

    /// The schedule of lockstep or replay: the ideal one, or the trace's.
    fn schedule(&self, ticks: u64) -> Result<Schedule, Failure> {
        let ideal = Schedule::Ideal { period_ns: 1_000_000_000 / u64::from(self.rate) };
        match (self.mode, &self.replay) {
            (Mode::Replay, None) => Err(Failure::input("--mode replay needs --replay FILE (a timing trace)")),
            (Mode::Replay, Some(path)) => {
                let schedule = Schedule::recorded(TimingTrace::load(path)?);
                match schedule.mismatch(self.rate, ticks) {
                    Some(why) => Err(Failure::input(format!("{}: timing trace of another run: {why}", path.display()))),
                    None => Ok(schedule),
                }
            }
            (_, Some(_)) => Err(Failure::input("--replay: only with --mode replay")),
            (_, None) => Ok(ideal),
        }
    }
}
