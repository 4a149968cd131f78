//! The in-process reference loop: the same per-tick functions as the
//! processes (plant-proc's [`Run`] with its tick policy, noise-proc's
//! [`NoiseInjector`], controller-proc's [`Controller`]), called directly,
//! in the order plant-proc's lockstep and replay loops run them.

use std::path::Path;

use bus::message::{OwnedCommand, OwnedState};
use controller_proc::{Controller, Velocity};
use models::Plant;
use noise_proc::NoiseInjector;
use plant_proc::policy::PolicyConfig;
use plant_proc::run::{Keep, Run};
use plant_proc::sim::PlantSim;
use plant_proc::stats::Outcome;
use plant_proc::timing::{Schedule, TimingTrace, TraceHeader};
use plant_proc::watchdog::{AfterTrip, SafeState};
use wire::law::{ControlLaw, DelayRounding};
use wire::{ControllerFile, PlantFile};

/// What one run is made of (the fields of its stack file: `stack::stack_file`).
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Plant file, relative to the workspace root.
    pub plant: &'static str,
    /// Controller file, relative to the workspace root.
    pub controller: &'static str,
    /// Ticks per second.
    pub rate: u32,
    /// Simulated seconds.
    pub duration: f64,
    /// Initial positions.
    pub initial: Vec<f64>,
    /// Position noise power (0: none).
    pub noise_power: f64,
    /// Noise seed.
    pub seed: u64,
    /// Velocity noise power (0: none).
    pub velocity_noise_power: f64,
    /// A plain LQR law's velocities (`--velocity`).
    pub velocity: Velocity,
    /// From this tick on the controller sends NaN (`--fault-nan-from`).
    pub fault_nan_from: Option<u64>,
}

impl Scenario {
    /// The paper's pendulum under its PDP design at 1 kHz for `duration` s
    /// from (0.05, 0.05), without noise.
    pub fn pendulum_pdp(duration: f64) -> Self {
        Self {
            plant: "plants/dip-cart.toml",
            controller: "controllers/dip-cart-pdp-paper.toml",
            rate: 1000,
            duration,
            initial: vec![0.05, 0.05],
            noise_power: 0.0,
            seed: 1,
            velocity_noise_power: 0.0,
            velocity: Velocity::Sensor,
            fault_nan_from: None,
        }
    }
}

/// The workspace root.
///
/// Read at run time, not with `env!`: a test binary that another checkout
/// built into the shared target folder would otherwise read that
/// checkout's files.
pub fn root() -> &'static Path {
    static ROOT: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    ROOT.get_or_init(|| {
        let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR");
        Path::new(&dir).join("..")
    })
}

/// Runs `s` in process under the ideal schedule (lockstep): returns the
/// trace (CSV, as plant-proc writes it) and the outcome.
pub fn run(s: &Scenario) -> (String, Outcome) {
    let (trace, outcome, _) = run_scheduled(s, &Schedule::Ideal { period_ns: 1_000_000_000 / u64::from(s.rate) });
    (trace, outcome)
}

/// Runs `s` in process under `schedule`, with plant-proc's default policy
/// (watchdog after 20 misses, zero input while safe, resume): the trace,
/// the outcome and the timing trace, as `plant-proc --mode replay` gives them.
pub fn run_scheduled(s: &Scenario, schedule: &Schedule) -> (String, Outcome, TimingTrace) {
    let plant_file = PlantFile::load(&root().join(s.plant)).expect("plant file");
    let file = ControllerFile::load(&root().join(s.controller)).expect("controller file");
    let plant = Plant::from_file(&plant_file);
    let names = plant.coordinates();
    let ticks = (s.duration * f64::from(s.rate)).round() as u64;
    let end = ticks as f64 / f64::from(s.rate);
    let law = ControlLaw::new(&file, f64::from(s.rate), DelayRounding::Refuse).expect("law");
    let mut controller = Controller::new(s.velocity.apply(law).expect("velocity source"));
    let period_ns = 1_000_000_000 / u64::from(s.rate);
    let noise = NoiseInjector::new(s.noise_power, s.velocity_noise_power, period_ns, s.seed);
    let policy = PolicyConfig {
        period_ns,
        inputs: plant.inputs(),
        watchdog: 20,
        safe: SafeState::Zero,
        after_trip: AfterTrip::Resume,
        input_limit: None,
    };
    let sim = PlantSim::new(plant, &s.initial, s.rate, 1);
    let mode = if schedule.trace().is_some() { "replay" } else { "lockstep" };
    let keep = Keep {
        trace_ticks: Some(ticks as usize),
        timing: Some((TraceHeader { rate_hz: s.rate, mode: mode.into() }, ticks as usize)),
    };
    let mut run = Run::new(sim, names, [end / 2.0, end], policy, keep);
    let mut inbox: Vec<Option<OwnedCommand>> = vec![None; ticks as usize];
    let (mut measurement, mut sensor) = (OwnedState::default(), OwnedState::default());
    for k in 0..ticks {
        if schedule.delivered(k) {
            run.measure(&mut measurement);
            noise.apply(&measurement.view(), &mut sensor);
            let mut command = OwnedCommand::default();
            if controller.step(&sensor.view(), &mut command) {
                if s.fault_nan_from.is_some_and(|n| k >= n) {
                    command.values.fill(f64::NAN);
                }
                inbox[k as usize] = Some(command);
            }
        }
        for a in schedule.arrivals(k) {
            let command = inbox[a.seq as usize].take().expect("the schedule takes in only answered ticks");
            run.admit(&command.view(), a.at_ns, a.at_ns - a.seq * period_ns, &mut |_| {});
        }
        run.close(schedule.late_ns(k), &mut |_| {});
    }
    let timing = run.timing_trace().expect("kept").clone();
    (run.trace_csv().expect("trace kept"), run.outcome(), timing)
}
