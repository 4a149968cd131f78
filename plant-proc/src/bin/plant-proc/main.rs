//! `plant-proc`: the plant simulator and clock master of a stack. It waits
//! for the rest of the set, runs the ticks in wall or lockstep mode, announces
//! the end of the run and writes the summary. See `--help`.

mod args;
mod lockstep;
mod ports;
mod wall;

use std::process::ExitCode;
use std::time::Instant;

use plant_proc::run::{Run, Summary};
use plant_proc::sim::PlantSim;
use wire::bus::handshake::{Expected, await_stack};
use wire::bus::os;
use wire::cli::{Failure, finish};

use crate::args::{Args, Mode};
use crate::ports::Ports;

fn main() -> ExitCode {
    match wire::cli::parse::<Args>("plant-proc") {
        Ok(args) => finish("plant-proc", run(&args)),
        Err(code) => code,
    }
}

fn run(args: &Args) -> Result<(), Failure> {
    let setup = args.setup()?;
    let domain = args.bus.domain()?;
    let silence = args.bus.silence()?;
    os::catch_termination();
    let ports = Ports::open(&domain).map_err(Failure::failed)?;
    await_stack(
        &ports.bus,
        Expected { extra_measurement_subscribers: usize::from(args.wait_for_recorder) },
        silence.startup,
    )
    .map_err(Failure::failed)?;
    wire::say!(
        "plant-proc: stack connected in domain {:?}: {} ticks at {} Hz, {:?} mode",
        domain.name(),
        setup.ticks,
        args.rate,
        args.mode
    );
    let sim = PlantSim::new(setup.plant, &args.initial, args.rate, args.substeps);
    let trace_ticks = args.trace.as_ref().map(|_| setup.ticks as usize);
    let mut run = Run::new(sim, setup.names, setup.window_s, trace_ticks);
    let start = Instant::now();
    let options = wall::Options::of(args);
    let result = match args.mode {
        Mode::Lockstep => {
            lockstep::run(&ports, &mut run, setup.ticks, silence.running, options.input_limit, options.safe)
        }
        Mode::Wall => wall::run(&ports, &mut run, setup.ticks, &options),
    };
    let wall_s = start.elapsed().as_secs_f64();
    // Announce the end whatever happened, so the other processes exit.
    let announced = ports.announce_end(&run);
    let error = result.as_ref().err().map(ToString::to_string);
    let summary = Summary {
        label: args.label.clone(),
        plant: args.plant.display().to_string(),
        mode: format!("{:?}", args.mode).to_lowercase(),
        rate_hz: args.rate,
        ticks_planned: setup.ticks,
        initial: args.initial.clone(),
        completed: result.is_ok() && run.sim().tick() == setup.ticks,
        error,
        outcome: run.outcome(),
        timing: run.timing(os::usage(), wall_s),
    };
    write_outputs(args, &run, &summary)?;
    ports.await_peers_gone(silence.running);
    let o = &summary.outcome;
    wire::say!(
        "plant-proc: {} of {} ticks in {wall_s:.2} s; final max|q| {:.3e}; {} deadline misses; loop latency p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        o.ticks,
        setup.ticks,
        o.final_max_abs_q,
        o.deadline_misses,
        summary.timing.loop_latency.p50_us,
        summary.timing.loop_latency.p99_us,
        summary.timing.loop_latency.max_us
    );
    if os::termination_requested() {
        return Ok(()); // SIGINT/SIGTERM: a clean, if partial, run
    }
    result.and(announced.map_err(Failure::failed))
}

/// The summary and the trace, written even when the run failed.
fn write_outputs(args: &Args, run: &Run, summary: &Summary) -> Result<(), Failure> {
    if let Some(path) = &args.summary {
        let text = serde_json::to_string_pretty(summary).map_err(Failure::failed)?;
        std::fs::write(path, text + "\n").map_err(|e| Failure::failed(format!("--summary {}: {e}", path.display())))?;
    }
    if let (Some(path), Some(csv)) = (&args.trace, run.trace_csv()) {
        std::fs::write(path, csv).map_err(|e| Failure::failed(format!("--trace {}: {e}", path.display())))?;
    }
    Ok(())
}
