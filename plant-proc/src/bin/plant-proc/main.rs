//! `plant-proc`: the plant simulator and clock master of a stack. It waits
//! for the rest of the set, runs the ticks in wall, lockstep or replay mode
//! (every mode through the one tick policy), announces the end of the run
//! and writes the summary and the traces. See `--help`.

mod args;
mod lockstep;
mod ports;
mod wall;

use std::process::ExitCode;
use std::time::Instant;

use bus::handshake::{Expected, await_stack};
use bus::os;
use plant_proc::policy::PolicyConfig;
use plant_proc::run::{Keep, Run, Summary};
use plant_proc::sim::PlantSim;
use plant_proc::timing::TraceHeader;
use plant_proc::watchdog::{AfterTrip, SafeState};
use wire::cli::{Failure, finish};

use crate::args::{After, Args, Mode, Safe};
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
    let ports = Ports::open(&domain, setup.plant.dof()).map_err(Failure::failed)?;
    await_stack(
        &ports.bus,
        Expected { extra_measurement_subscribers: usize::from(args.wait_for_recorder), inputs: setup.plant.inputs() },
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
    let policy = policy_config(args, &sim);
    let mode = format!("{:?}", args.mode).to_lowercase();
    // A replay keeps its own timing trace, to say whether it followed the recorded one.
    let timing = (args.timing_trace.is_some() || args.mode == Mode::Replay)
        .then(|| (TraceHeader { rate_hz: args.rate, mode: mode.clone() }, setup.ticks as usize));
    let keep = Keep { trace_ticks: args.trace.as_ref().map(|_| setup.ticks as usize), timing };
    let mut run = Run::new(sim, setup.names, setup.window_s, policy, keep);
    let mut announcer = ports.announcer(&policy);
    let start = Instant::now();
    let result = match args.mode {
        Mode::Wall => {
            wall::prepare(args.rt);
            wall::run(&ports, &mut run, setup.ticks, &mut announcer)
        }
        Mode::Lockstep | Mode::Replay => lockstep::run(
            &ports,
            &mut run,
            setup.ticks,
            silence.running,
            &setup.schedule,
            args.mode == Mode::Replay,
            &mut announcer,
        ),
    };
    if let (Some(recorded), Some(replayed)) = (setup.schedule.trace(), run.timing_trace()) {
        say_replay_match(recorded, replayed);
    }
    let wall_s = start.elapsed().as_secs_f64();
    // Announce the end whatever happened, so the other processes exit.
    let announced = ports.announce_end(&run);
    let error = result.as_ref().err().map(ToString::to_string);
    let summary = Summary {
        label: args.label.clone(),
        plant: args.plant.display().to_string(),
        mode,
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

/// The tick policy of the flags.
fn policy_config(args: &Args, sim: &PlantSim) -> PolicyConfig {
    PolicyConfig {
        period_ns: sim.period_ns(),
        inputs: sim.plant().inputs(),
        watchdog: args.watchdog,
        safe: match args.safe_state {
            Safe::Zero => SafeState::Zero,
            Safe::Hold => SafeState::Hold,
        },
        after_trip: match args.after_trip {
            After::Resume => AfterTrip::Resume,
            After::Stay => AfterTrip::Stay,
        },
        input_limit: args.input_limit,
    }
}

/// Whether the replay's ticks came out as recorded (on time, missed, safe;
/// a synthesized trace knows no watchdog, so there safe counts as missed).
fn say_replay_match(recorded: &plant_proc::timing::TimingTrace, replayed: &plant_proc::timing::TimingTrace) {
    use plant_proc::timing::TickState;
    let synthetic = recorded.header.mode == "synthetic";
    let state = |t: &plant_proc::timing::TimingTrace, k| match t.state(k) {
        TickState::Safe if synthetic => TickState::Missed,
        s => s,
    };
    let differ: Vec<u64> = (0..replayed.ticks()).filter(|&k| state(recorded, k) != state(replayed, k)).collect();
    match differ.first() {
        None => wire::say!("plant-proc: replay: all {} ticks in the state the trace recorded", replayed.ticks()),
        Some(first) => wire::say!(
            "plant-proc: replay: {} of {} ticks in another state than the trace recorded (the first: tick {first}, {} here, {} there)",
            differ.len(),
            replayed.ticks(),
            replayed.state(*first).name(),
            recorded.state(*first).name()
        ),
    }
}

/// The summary and the traces, written even when the run failed.
fn write_outputs(args: &Args, run: &Run, summary: &Summary) -> Result<(), Failure> {
    if let Some(path) = &args.summary {
        let text = serde_json::to_string_pretty(summary).map_err(Failure::failed)?;
        std::fs::write(path, text + "\n").map_err(|e| Failure::failed(format!("--summary {}: {e}", path.display())))?;
    }
    if let (Some(path), Some(csv)) = (&args.trace, run.trace_csv()) {
        std::fs::write(path, csv).map_err(|e| Failure::failed(format!("--trace {}: {e}", path.display())))?;
    }
    if let (Some(path), Some(timing)) = (&args.timing_trace, run.timing_trace()) {
        std::fs::write(path, timing.to_text())
            .map_err(|e| Failure::failed(format!("--timing-trace {}: {e}", path.display())))?;
    }
    Ok(())
}
