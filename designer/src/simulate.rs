//! The nonlinear check of a design: the plant's nonlinear model (the same
//! code the simulator process integrates) under a controller file's law,
//! sampled at a fixed rate with a zero-order hold and an exact delay line
//! (§4.1, Fig. 3; §4.2, Fig. 7).
//!
//! Each tick k: measure `q_k`, compute `u_k`, hold it for one RK4 step. The
//! PDP law `u = -P q(t) - D q(t - tau)` reads `q_{k-N}` from a circular
//! buffer of exactly `N = tau * rate` samples (read, then overwrite: a
//! buffer of N + 1 would add a tick of delay), filled with `q_0` at the start
//! (constant initial history).

use models::{Plant, Rk4};
use nalgebra::{DMatrix, DVector};
use wire::ControllerFile;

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
    /// The delay is not a whole number of ticks.
    #[error("tau = {tau} s is {ticks} ticks at {rate_hz} Hz: not a whole number of ticks")]
    FractionalDelay {
        /// The delay, s.
        tau: f64,
        /// The rate, Hz.
        rate_hz: f64,
        /// `tau * rate`.
        ticks: f64,
    },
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
    let law = Law::new(controller, rate_hz, initial)?;
    let dt = 1.0 / rate_hz;
    let ticks = (duration_s * rate_hz).round() as usize;
    let (mut q, mut qd) = (initial.to_vec(), vec![0.0; n]);
    let mut rk4 = Rk4::new(n);
    let mut law = law;
    let mut out = Trajectory { time: Vec::new(), position: Vec::new(), input: Vec::new() };
    for k in 0..=ticks {
        let u = law.command(&q, &qd);
        out.time.push(k as f64 * dt);
        out.position.push(q.clone());
        out.input.push(u.clone());
        if k < ticks {
            rk4.step(plant, &mut q, &mut qd, &u, dt);
        }
    }
    Ok(out)
}

/// A controller file's law with its delay line.
enum Law {
    Pdp { p: DMatrix<f64>, d: DMatrix<f64>, buffer: Vec<Vec<f64>>, next: usize },
    Lqr { k: DMatrix<f64> },
}

impl Law {
    fn new(c: &ControllerFile, rate_hz: f64, initial: &[f64]) -> Result<Self, SimulateError> {
        let matrix = |rows: &[Vec<f64>]| DMatrix::from_row_iterator(rows.len(), rows[0].len(), rows.concat());
        match (&c.pdp, &c.lqr) {
            (Some(pdp), _) => {
                let ticks = pdp.tau_s * rate_hz;
                let taps = ticks.round();
                if (ticks - taps).abs() > 1e-6 * ticks.max(1.0) || taps < 1.0 {
                    return Err(SimulateError::FractionalDelay { tau: pdp.tau_s, rate_hz, ticks });
                }
                Ok(Self::Pdp {
                    p: matrix(&pdp.position_gain),
                    d: matrix(&pdp.delayed_gain),
                    buffer: vec![initial.to_vec(); taps as usize],
                    next: 0,
                })
            }
            (None, Some(lqr)) => Ok(Self::Lqr { k: matrix(&lqr.state_gain) }),
            (None, None) => Err(SimulateError::Mismatch("controller file has no law".into())),
        }
    }

    fn command(&mut self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let qv = DVector::from_column_slice(q);
        let u = match self {
            Self::Pdp { p, d, buffer, next } => {
                let delayed = DVector::from_column_slice(&buffer[*next]);
                buffer[*next].copy_from_slice(q);
                *next = (*next + 1) % buffer.len();
                -(&*p * &qv) - &*d * delayed
            }
            Self::Lqr { k } => {
                let x = DVector::from_iterator(2 * q.len(), q.iter().chain(qd).copied());
                -(&*k * x)
            }
        };
        u.iter().copied().collect()
    }
}
