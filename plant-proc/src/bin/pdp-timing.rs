//! `pdp-timing`: timing as data. Summarize a timing trace (`show`), fit a
//! timing model to wall runs' traces (`fit`), and draw a trace from a model
//! at a scale for a lockstep run to replay (`synth`; `plant-proc --mode
//! replay --replay FILE`). See plant_proc::timing for the trace's schema and
//! wire::timing_model for the model's.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use plant_proc::timing::{Ingredients, TickState, TimingTrace, fit, synthesize};
use wire::cli::{Failure, finish};
use wire::timing_model::{Distribution, Misses, TimingModel};

/// Timing traces and timing models of the stack.
#[derive(Debug, Parser)]
#[command(name = "pdp-timing", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// What a trace holds: ticks on time, missed, safe; latency percentiles;
    /// stalls; lost samples.
    Show {
        /// The trace (`plant-proc --timing-trace`).
        trace: PathBuf,
    },
    /// A timing model fitted to one or more wall runs' traces, pooled.
    Fit {
        /// The traces.
        #[arg(required = true)]
        traces: Vec<PathBuf>,
        /// The model file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// A trace drawn from a model (or from i.i.d. misses alone) at a scale.
    Synth {
        /// The model file; or give --miss-probability.
        #[arg(long, value_name = "FILE", required_unless_present = "miss_probability")]
        model: Option<PathBuf>,
        /// Instead of a model: every command at the start of its tick, each
        /// missing it (arriving at the next tick's start) with this probability.
        #[arg(long, value_name = "P", conflicts_with = "model")]
        miss_probability: Option<f64>,
        /// Latencies, lateness, miss probability and stall rate times this.
        #[arg(long, default_value_t = 1.0)]
        scale: f64,
        /// Leave out ingredients: jitter (latencies at their median), misses,
        /// stalls, lost (samples lost in a stall's burst).
        #[arg(long, value_delimiter = ',')]
        without: Vec<Ingredient>,
        /// Ticks per second.
        #[arg(long)]
        rate: u32,
        /// Simulated seconds.
        #[arg(long)]
        duration: f64,
        /// The draw's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The trace to write.
        #[arg(long)]
        out: PathBuf,
    },
}

/// An ingredient of a timing model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Ingredient {
    /// Latencies drawn from the distribution.
    Jitter,
    /// Commands that miss their tick.
    Misses,
    /// Stalls of the plant.
    Stalls,
    /// Samples lost in a stall's burst.
    Lost,
}

fn main() -> ExitCode {
    match wire::cli::parse::<Cli>("pdp-timing") {
        Ok(cli) => finish("pdp-timing", run(&cli)),
        Err(code) => code,
    }
}

fn run(cli: &Cli) -> Result<(), Failure> {
    match &cli.command {
        Command::Show { trace } => {
            show(trace, &TimingTrace::load(trace)?);
            Ok(())
        }
        Command::Fit { traces, out } => {
            let loaded: Vec<TimingTrace> = traces.iter().map(|p| TimingTrace::load(p)).collect::<Result<_, _>>()?;
            if let Some(t) = loaded.iter().find(|t| t.header.rate_hz != loaded[0].header.rate_hz) {
                return Err(Failure::input(format!(
                    "the traces were recorded at different rates ({} and {} Hz): fit each rate on its own",
                    loaded[0].header.rate_hz, t.header.rate_hz
                )));
            }
            let names: Vec<String> = traces.iter().map(|p| p.display().to_string()).collect();
            let ticks: u64 = loaded.iter().map(TimingTrace::ticks).sum();
            let note = format!("fitted from {} ({ticks} ticks at {} Hz)", names.join(", "), loaded[0].header.rate_hz);
            let model = fit(&loaded.iter().collect::<Vec<_>>(), note);
            write(out, &model.to_toml_string())?;
            wire::say!("pdp-timing: {}: {}", out.display(), summary(&model));
            Ok(())
        }
        Command::Synth { model, miss_probability, scale, without, rate, duration, seed, out } => {
            let model = match (model, miss_probability) {
                (Some(path), _) => TimingModel::load(path)?,
                (None, Some(p)) => misses_only(*p)?,
                (None, None) => return Err(Failure::input("give --model FILE or --miss-probability P")),
            };
            if !(scale.is_finite() && *scale >= 0.0) {
                return Err(Failure::input(format!("--scale {scale}: must be a finite number >= 0")));
            }
            if *rate == 0 || 1_000_000_000 % rate != 0 {
                return Err(Failure::input(format!("--rate {rate}: must divide 1e9 (1000, 2000, 500, ...)")));
            }
            if !(duration.is_finite() && *duration > 0.0) {
                return Err(Failure::input(format!("--duration {duration}: must be a positive number of seconds")));
            }
            let ingredients = Ingredients {
                jitter: !without.contains(&Ingredient::Jitter),
                misses: !without.contains(&Ingredient::Misses),
                stalls: !without.contains(&Ingredient::Stalls),
                lost: !without.contains(&Ingredient::Lost),
            };
            let ticks = (duration * f64::from(*rate)).round() as u64;
            let trace = synthesize(&model, *scale, ingredients, *rate, ticks, *seed);
            write(out, &trace.to_text())?;
            let [on_time, missed, _] = trace.state_counts();
            wire::say!("pdp-timing: {}: {ticks} ticks, {on_time} on time, {missed} missed", out.display());
            Ok(())
        }
    }
}

/// Every command at its tick's start, a fraction `p` a tick late.
fn misses_only(p: f64) -> Result<TimingModel, Failure> {
    if !(0.0..=1.0).contains(&p) {
        return Err(Failure::input(format!("--miss-probability {p}: must be in [0, 1]")));
    }
    Ok(TimingModel {
        note: format!("every command at the start of its tick; each misses it with probability {p}"),
        latency_us: Distribution::constant(0.0),
        misses: Some(Misses { probability: p, late_by_us: Distribution::constant(0.0) }),
        stalls: None,
    })
}

fn write(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| Failure::input(format!("{}: cannot write: {e}", path.display())))
}

fn summary(m: &TimingModel) -> String {
    let l = &m.latency_us;
    let misses = m.misses.as_ref().map_or("no misses".into(), |x| format!("misses {:.2e}", x.probability));
    let stalls = m.stalls.as_ref().map_or("no stalls".into(), |s| {
        format!("stalls {:.3}/s of median {:.1} ms, relay depth {}", s.per_second, s.length_ms.median(), s.relay_depth)
    });
    format!(
        "latency p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us; {misses}; {stalls}",
        l.quantile(0.5),
        l.quantile(0.99),
        l.quantile(0.999)
    )
}

fn show(path: &Path, trace: &TimingTrace) {
    let [on_time, missed, safe] = trace.state_counts();
    let model = fit(&[trace], String::new());
    let arrived: std::collections::HashSet<u64> = trace.arrivals().iter().map(|a| a.seq).collect();
    let lost = (0..trace.ticks()).filter(|k| !arrived.contains(k)).count();
    let first_safe = (0..trace.ticks()).find(|&k| trace.state(k) == TickState::Safe);
    println!(
        "{}: {} mode, {} Hz, {} ticks: {on_time} on time, {missed} missed, {safe} safe{}; {lost} samples never answered",
        path.display(),
        trace.header.mode,
        trace.header.rate_hz,
        trace.ticks(),
        first_safe.map_or(String::new(), |k| format!(" (first at tick {k})"))
    );
    println!("  {}", summary(&model));
}
