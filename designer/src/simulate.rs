//! The nonlinear check of a design: the plant's nonlinear model (the same
//! code the simulator process integrates) under a controller file's law,
//! sampled at a fixed rate with a zero-order hold and an exact delay line
//! (§4.1, Fig. 3; §4.2, Fig. 7).
//!
//! Each tick k: measure `q_k`, compute `u_k` by the controller file's
//! [`ControlLaw`] (the same code `controller-proc` runs), hold it for one RK4
//! step.

use models::{Plant, Rk4};
use wire::ControllerFile;
use wire::law::{ControlLaw, DelayRounding, LawError};

/// A simulated trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Sample times, s.
    pub time: Vec<f64>,
    /// `q` at each sample.
    pub position: Vec<Vec<f64>>,
    /// `u` at each sample.
    pub input: Vec<Vec<f64>>,
}

impl Trajectory {
    /// `max_i |q_i|` at the last sample.
    pub fn final_deviation(&self) -> f64 {
        self.position.last().map_or(f64::NAN, |q| q.iter().fold(0.0, |a, v| a.max(v.abs())))
    }
}

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulateError {
    /// The controller's law cannot run at this rate.
    #[error(transparent)]
    Law(#[from] LawError),
    /// The controller does not fit the plant, or the initial state is wrong.
    #[error("{0}")]
    Mismatch(String),
}

/// Simulates `plant` under `controller` at `rate_hz` for `duration_s` from
/// rest at `initial` (with constant initial history).
pub fn simulate(
    plant: &Plant,
    controller: &ControllerFile,
    rate_hz: f64,
    duration_s: f64,
    initial: &[f64],
) -> Result<Trajectory, SimulateError> {
    let (n, m) = (plant.dof(), plant.inputs());
    if controller.dof != n || controller.inputs != m || initial.len() != n {
        return Err(SimulateError::Mismatch(format!(
            "plant has {n} coordinates and {m} inputs, controller {} and {}, initial state {} values",
            controller.dof,
            controller.inputs,
            initial.len()
        )));
    }
    let mut law = ControlLaw::new(controller, rate_hz, DelayRounding::Refuse)?;
    let dt = 1.0 / rate_hz;
    let ticks = (duration_s * rate_hz).round() as usize;
    let (mut q, mut qd) = (initial.to_vec(), vec![0.0; n]);
    let mut rk4 = Rk4::new(n);
    let mut out = Trajectory { time: Vec::new(), position: Vec::new(), input: Vec::new() };
    for k in 0..=ticks {
        let mut u = vec![0.0; m];
        law.command(&q, &qd, &mut u);
        out.time.push(k as f64 * dt);
        out.position.push(q.clone());
        out.input.push(u.clone());
        if k < ticks {
            rk4.step(plant, &mut q, &mut qd, &u, dt);
        }
    }
    Ok(out)
}
