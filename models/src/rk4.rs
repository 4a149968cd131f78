//! The classical fourth-order Runge-Kutta method for `q'' = a(q, q')`, with
//! the input held constant over the step (zero-order hold, as a sampled
//! controller's command is).

use crate::Plant;

/// RK4 integrator for second-order systems that owns its scratch buffers:
/// they are allocated once in [`Rk4::new`], and [`Rk4::step`] allocates
/// nothing, so it can run in the simulator's tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Rk4 {
    /// Stage position.
    qt: Vec<f64>,
    /// Stage velocity.
    vt: Vec<f64>,
    /// Stage acceleration.
    acc: Vec<f64>,
    /// Weighted sum of the stage velocities (1, 2, 2, 1).
    sum_v: Vec<f64>,
    /// Weighted sum of the stage accelerations (1, 2, 2, 1).
    sum_a: Vec<f64>,
}

impl Rk4 {
    /// An integrator for plants of `dof` degrees of freedom.
    pub fn new(dof: usize) -> Self {
        let z = vec![0.0; dof];
        Self { qt: z.clone(), vt: z.clone(), acc: z.clone(), sum_v: z.clone(), sum_a: z }
    }

    /// The number of degrees of freedom this integrator was made for.
    pub fn dof(&self) -> usize {
        self.qt.len()
    }

    /// Advances `(q, q')` of `plant` by `dt` with the input `u` held constant
    /// (zero-order hold). Error O(dt⁵) per step, O(dt⁴) over a fixed time.
    ///
    /// # Panics
    /// If `plant`, `q` or `qd` does not have [`Rk4::dof`] degrees of freedom,
    /// or `u` has fewer entries than the plant has inputs.
    pub fn step(&mut self, plant: &Plant, q: &mut [f64], qd: &mut [f64], u: &[f64], dt: f64) {
        assert_eq!(plant.dof(), self.dof(), "Rk4 for {} DOF got a plant of {}", self.dof(), plant.dof());
        self.step_with(|q, v, a| plant.acceleration(q, v, u, a), q, qd, dt);
    }

    /// Advances `(q, q')` by `dt` for any `q'' = accel(q, q')`, where
    /// `accel(q, q', q'')` writes `q''`. [`Rk4::step`] is this with
    /// [`Plant::acceleration`].
    ///
    /// # Panics
    /// If `q` or `qd` does not have [`Rk4::dof`] entries.
    pub fn step_with(
        &mut self,
        mut accel: impl FnMut(&[f64], &[f64], &mut [f64]),
        q: &mut [f64],
        qd: &mut [f64],
        dt: f64,
    ) {
        let n = self.dof();
        assert!(q.len() == n && qd.len() == n, "Rk4 for {n} DOF got q, q' of {}, {}", q.len(), qd.len());
        let half = 0.5 * dt;
        // Stage 1 at (q, q').
        accel(q, qd, &mut self.acc);
        self.vt.copy_from_slice(qd);
        self.sum_v.copy_from_slice(qd);
        self.sum_a.copy_from_slice(&self.acc);
        // Stages 2 and 3 at the midpoint, stage 4 at the end, each from the
        // previous stage's velocity and acceleration (in vt and acc).
        for (weight, h) in [(2.0, half), (2.0, half), (1.0, dt)] {
            for i in 0..n {
                self.qt[i] = q[i] + h * self.vt[i];
                self.vt[i] = qd[i] + h * self.acc[i];
            }
            accel(&self.qt, &self.vt, &mut self.acc);
            for i in 0..n {
                self.sum_v[i] += weight * self.vt[i];
                self.sum_a[i] += weight * self.acc[i];
            }
        }
        let sixth = dt / 6.0;
        for i in 0..n {
            q[i] += sixth * self.sum_v[i];
            qd[i] += sixth * self.sum_a[i];
        }
    }
}
