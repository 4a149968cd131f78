//! The in-process reference loop: the same per-tick functions as the
//! processes (plant-proc's [`Run`], noise-proc's [`NoiseInjector`],
//! controller-proc's [`Controller`]), called directly, in lockstep order.

use std::path::Path;

use controller_proc::{Controller, Velocity};
use models::Plant;
use noise_proc::NoiseInjector;
use plant_proc::run::Run;
use plant_proc::sim::{PlantSim, Switch};
use plant_proc::stats::Outcome;
use wire::law::{ControlLaw, DelayRounding};
use wire::{ControllerFile, PlantFile};

/// What one run is made of (the flags of `scripts/run-stack.sh`).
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
        }
    }
}

/// The workspace root.
pub fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// Runs `s` in process: returns the trace (CSV, as plant-proc writes it)
/// and the outcome.
pub fn run(s: &Scenario) -> (String, Outcome) {
    let plant_file = PlantFile::load(&root().join(s.plant)).expect("plant file");
    let file = ControllerFile::load(&root().join(s.controller)).expect("controller file");
    let plant = Plant::from_file(&plant_file);
    let names = plant.coordinates();
    let ticks = (s.duration * f64::from(s.rate)).round() as u64;
    let end = ticks as f64 / f64::from(s.rate);
    let law = ControlLaw::new(&file, f64::from(s.rate), DelayRounding::Refuse).expect("law");
    let mut controller = Controller::new(law, f64::from(s.rate), Velocity::Sensor, None);
    let noise = NoiseInjector::new(s.noise_power, s.velocity_noise_power, 1_000_000_000 / u64::from(s.rate), s.seed);
    let sim = PlantSim::new(plant, &s.initial, s.rate, 1);
    let mut run = Run::new(sim, names, [end / 2.0, end], Some(ticks as usize));
    for _ in 0..ticks {
        let sensor = noise.apply(&run.measurement());
        let command = controller.step(&sensor).expect("a command every tick");
        run.close_tick(&[Switch::new(0, command.input())]);
    }
    (run.trace_csv().expect("trace kept"), run.outcome())
}
