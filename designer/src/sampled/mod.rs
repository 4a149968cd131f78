//! The sampled loop the stack runs, exactly: the linearized plant under a
//! zero-order hold, the controller file's law at the tick rate as a
//! discrete-time system ([`DigitalController`]), each command taking effect
//! a constant latency `L < h` after its sample, and the band-limited sensor
//! noise of noise-proc (one independent sample per tick, variance `P / h`).
//!
//! The state of the loop at tick k is `z_k = [x_k; ξ_k; u_k⁻]`: the plant
//! `x = [q; q']`, the controller's state, and the input held at the start
//! of the tick. Over a tick the plant sees `u_k⁻` on `[0, L)` and the new
//! command `u_k` on `[L, h)`:
//!
//! `x_{k+1} = Φ x_k + Γ_e u_k⁻ + Γ_l u_k`, `Φ = e^{Ah}`,
//! `Γ_l = ∫_0^{h-L} e^{As} ds B`, `Γ_e = e^{A(h-L)} ∫_0^L e^{As} ds B`,
//!
//! so `z_{k+1} = F z_k + G w_k` with `w = [n; m]` the position and velocity
//! noise ([`SampledLoop`]). A command that misses its tick (it is dropped,
//! the plant holds `u_k⁻` through the tick) gives another pair `(F', G')`,
//! and each latency its own. With the latency drawn independently from
//! tick to tick, and misses at probability p ([`LoopTiming`]), the loop is
//! a jump-linear system whose second moment is the fixed point of
//! `Σ = Σ_i p_i (F_i Σ F_iᵀ + G_i W G_iᵀ)` ([`moments`]): the prediction
//! takes a target's jitter and misses exactly (its stalls, which are not
//! independent from tick to tick, it does not).
//!
//! The stability of the loop is the spectral radius ρ of F (the decay rate
//! `ln(ρ) · rate` is the sampled counterpart of the delay equation's
//! spectral abscissa); with misses, mean-square stability is that of the
//! second-moment recursion.

mod controller;
pub mod moments;
mod plant;
pub mod rate;

use models::LinearPlant;
use nalgebra::{Complex, DMatrix};

pub use controller::{DigitalController, VelocitySource};
pub use plant::Hold;

use crate::noise::{Covariance, SensorNoise};
use wire::timing_model::TimingModel;

/// Why the sampled loop cannot be built or has no steady state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampledError {
    /// The delay is not a whole number of ticks.
    #[error("tau = {tau} s is not a whole number of ticks at {rate_hz} Hz")]
    FractionalDelay {
        /// The delay, s.
        tau: f64,
        /// The rate, Hz.
        rate_hz: f64,
    },
    /// A Kalman filter runs only at its design rate.
    #[error("the Kalman filter was designed for {designed_hz} Hz, not {rate_hz} Hz")]
    RateMismatch {
        /// `lqr.kalman.rate_hz`.
        designed_hz: f64,
        /// The rate asked for.
        rate_hz: f64,
    },
    /// The controller file has no law.
    #[error("controller file has no law")]
    NoLaw,
    /// The latency is not in `[0, h)`.
    #[error("latency {latency_s} s: must be at least 0 and less than one tick ({tick_s} s)")]
    Latency {
        /// The latency, s.
        latency_s: f64,
        /// One tick, s.
        tick_s: f64,
    },
    /// The noise is not sampled once per tick.
    #[error("noise sample time {sample_time_s} s: the sampled loop takes one noise sample per tick ({tick_s} s)")]
    SampleTime {
        /// The noise's sample time, s.
        sample_time_s: f64,
        /// One tick, s.
        tick_s: f64,
    },
    /// The rate is not positive and finite.
    #[error("rate {0} Hz: must be a positive number")]
    Rate(f64),
    /// The timing's probabilities are not a distribution.
    #[error(
        "timing: probabilities {0:?} (latencies, and misses last) must be >= 0, sum to 1, and leave some commands on time"
    )]
    Probabilities(Vec<f64>),
    /// The mass matrix is singular.
    #[error("the mass matrix is singular")]
    SingularMass,
    /// The eigenvalues of the loop could not be computed.
    #[error("the eigenvalues of the {0}-state sampled loop did not converge")]
    Eigenvalues(usize),
    /// The loop is not stable: no steady state.
    #[error("the sampled loop is not stable (spectral radius {0:.6}): no steady state")]
    Unstable(f64),
    /// The loop is stable with every command on time, but not in mean
    /// square under its timing.
    #[error(
        "the sampled loop (spectral radius {radius:.6} with every command on time) is not stable in mean square under its timing ({miss_probability} of commands missed): no steady state"
    )]
    UnstableInMeanSquare {
        /// The spectral radius of the on-time loop.
        radius: f64,
        /// The miss probability.
        miss_probability: f64,
    },
}

/// When a loop's commands arrive, independently from tick to tick.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopTiming {
    /// `(probability, latency s)` of an on-time command (each latency less
    /// than a tick); with the misses, the probabilities sum to 1.
    pub latencies: Vec<(f64, f64)>,
    /// A command misses its tick: it is dropped, the plant holds its input.
    pub miss_probability: f64,
}

impl LoopTiming {
    /// Every command `latency_s` after its sample.
    pub fn constant(latency_s: f64) -> Self {
        Self::with_misses(latency_s, 0.0)
    }

    /// Commands `latency_s` after their sample, a fraction `p` missed.
    pub fn with_misses(latency_s: f64, p: f64) -> Self {
        Self { latencies: vec![(1.0 - p, latency_s)], miss_probability: p }
    }

    /// A timing model's at `scale`, for a tick of `tick_s`: the latency
    /// distribution as `points` equally likely latencies (its quantiles at
    /// the midpoints), a latency of a tick or more counted as a miss, and
    /// the model's misses; its stalls are not modelled. Commands arrive in
    /// order, so a command late by k ticks more than its own also makes the
    /// k commands after it miss: each miss counts `1 + E[k]` times (over
    /// the lateness quantiles), as if those misses were independent.
    pub fn of_model(model: &TimingModel, scale: f64, tick_s: f64, points: usize) -> Self {
        let p = model.misses.as_ref().map_or(0.0, |m| {
            let forced: f64 = (0..points)
                .map(|i| (m.late_by_us.quantile((i as f64 + 0.5) / points as f64) * 1e-6 * scale / tick_s).floor())
                .sum::<f64>()
                / points as f64;
            (m.probability * scale * (1.0 + forced)).min(1.0)
        });
        let each = (1.0 - p) / points as f64;
        let (mut latencies, mut miss_probability) = (Vec::new(), p);
        for i in 0..points {
            let latency = model.latency_us.quantile((i as f64 + 0.5) / points as f64) * 1e-6 * scale;
            if latency < tick_s { latencies.push((each, latency)) } else { miss_probability += each }
        }
        Self { latencies, miss_probability }
    }

    fn check(&self, tick_s: f64) -> Result<(), SampledError> {
        if let Some(&(_, latency_s)) = self.latencies.iter().find(|(_, l)| !(*l >= 0.0 && *l < tick_s)) {
            return Err(SampledError::Latency { latency_s, tick_s });
        }
        let p: Vec<f64> = self.latencies.iter().map(|l| l.0).chain([self.miss_probability]).collect();
        let sum: f64 = p.iter().sum();
        if p.iter().any(|x| !(*x >= 0.0)) || (sum - 1.0).abs() > 1e-9 || self.miss_probability >= 1.0 {
            return Err(SampledError::Probabilities(p));
        }
        Ok(())
    }
}

/// The sampled loop of a plant and a digital controller.
#[derive(Debug, Clone)]
pub struct SampledLoop {
    n: usize,
    m: usize,
    rate_hz: f64,
    miss_probability: f64,
    /// Every command on time at the most likely latency: its stability is
    /// the loop's.
    nominal: (DMatrix<f64>, DMatrix<f64>),
    /// `(probability, F, G)` of each mode of the timing.
    modes: Vec<(f64, DMatrix<f64>, DMatrix<f64>)>,
}

/// The spectral radius of a loop and what it means in continuous time.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// ρ, the largest eigenvalue modulus of F.
    pub radius: f64,
    /// `ln(ρ) · rate`, s⁻¹ (negative when stable).
    pub decay_rate: f64,
    /// The eigenvalues of F of the largest moduli (at most 8), largest first.
    pub dominant: Vec<Complex<f64>>,
    /// The number of states of the loop.
    pub states: usize,
}

impl SampledLoop {
    /// `plant` under `controller` at `rate_hz`, each command acting
    /// `latency_s` (in `[0, 1 / rate)`) after its sample.
    pub fn new(
        plant: &LinearPlant,
        controller: &DigitalController,
        rate_hz: f64,
        latency_s: f64,
    ) -> Result<Self, SampledError> {
        Self::with_timing(plant, controller, rate_hz, &LoopTiming::constant(latency_s))
    }

    /// `plant` under `controller` at `rate_hz`, the commands arriving as `timing` says.
    pub fn with_timing(
        plant: &LinearPlant,
        controller: &DigitalController,
        rate_hz: f64,
        timing: &LoopTiming,
    ) -> Result<Self, SampledError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(SampledError::Rate(rate_hz));
        }
        let h = 1.0 / rate_hz;
        timing.check(h)?;
        let rows = Rows::new(plant, controller);
        let mut modes = Vec::with_capacity(timing.latencies.len() + 1);
        for &(p, latency) in &timing.latencies {
            let (f, g) = rows.on_time(&Hold::new(plant, h, latency)?);
            modes.push((p, f, g));
        }
        let nominal = modes.iter().max_by(|a, b| a.0.total_cmp(&b.0)).map(|(_, f, g)| (f.clone(), g.clone()));
        let nominal = nominal.ok_or_else(|| SampledError::Probabilities(vec![timing.miss_probability]))?;
        if timing.miss_probability > 0.0 {
            let (f, g) = rows.missed(&Hold::new(plant, h, 0.0)?);
            modes.push((timing.miss_probability, f, g));
        }
        let (n, m) = (plant.dof(), plant.inputs());
        Ok(Self { n, m, rate_hz, miss_probability: timing.miss_probability, nominal, modes })
    }

    /// The number of states `2n + r + m`.
    pub fn states(&self) -> usize {
        self.nominal.0.nrows()
    }

    /// The spectral radius of the loop (every command on time, at the most
    /// likely latency).
    pub fn stability(&self) -> Result<Stability, SampledError> {
        let f = &self.nominal.0;
        let mut eigenvalues = crate::eigen::eigenvalues(f).ok_or(SampledError::Eigenvalues(f.nrows()))?;
        eigenvalues.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        let radius = eigenvalues.first().map_or(0.0, |z| z.norm());
        eigenvalues.truncate(8);
        Ok(Stability { radius, decay_rate: radius.ln() * self.rate_hz, dominant: eigenvalues, states: f.nrows() })
    }

    /// The steady-state covariance under `noise` (its sample time must be
    /// the tick) and the loop's timing.
    pub fn covariance(&self, noise: &SensorNoise) -> Result<Covariance, SampledError> {
        let h = 1.0 / self.rate_hz;
        if (noise.sample_time_s - h).abs() > 1e-9 * h {
            return Err(SampledError::SampleTime { sample_time_s: noise.sample_time_s, tick_s: h });
        }
        let stability = self.stability()?;
        if stability.radius >= 1.0 {
            return Err(SampledError::Unstable(stability.radius));
        }
        let n = self.n;
        let mut w = DMatrix::zeros(2 * n, 2 * n);
        w.view_mut((0, 0), (n, n)).fill_diagonal(noise.position_power / h);
        w.view_mut((n, n), (n, n)).fill_diagonal(noise.velocity_power / h);
        let modes: Vec<moments::Mode> =
            self.modes.iter().map(|(p, f, g)| moments::Mode { probability: *p, f, g }).collect();
        let sigma = moments::second_moment(&modes, &w).ok_or(SampledError::UnstableInMeanSquare {
            radius: stability.radius,
            miss_probability: self.miss_probability,
        })?;
        let held = self.states() - self.m;
        let block = |at: usize, size: usize| sigma.view((at, at), (size, size)).into_owned();
        Ok(Covariance { position: block(0, n), velocity: block(n, n), input: block(held, self.m) })
    }
}

/// The rows of `F` and `G` common to the modes, and the command
/// `u_k = U_z z + U_w w`.
struct Rows {
    n: usize,
    m: usize,
    held: usize,
    f: DMatrix<f64>,
    g: DMatrix<f64>,
    u_z: DMatrix<f64>,
    u_w: DMatrix<f64>,
}

impl Rows {
    fn new(plant: &LinearPlant, c: &DigitalController) -> Self {
        let (n, m, r) = (plant.dof(), plant.inputs(), c.states());
        let dim = 2 * n + r + m;
        let mut u_z = DMatrix::zeros(m, dim);
        u_z.view_mut((0, 0), (m, n)).copy_from(&c.d_y);
        u_z.view_mut((0, n), (m, n)).copy_from(&c.d_v);
        u_z.view_mut((0, 2 * n), (m, r)).copy_from(&c.c);
        let mut u_w = DMatrix::zeros(m, 2 * n);
        u_w.view_mut((0, 0), (m, n)).copy_from(&c.d_y);
        u_w.view_mut((0, n), (m, n)).copy_from(&c.d_v);
        let (mut f, mut g) = (DMatrix::zeros(dim, dim), DMatrix::zeros(dim, 2 * n));
        f.view_mut((2 * n, 0), (r, n)).copy_from(&c.b_y);
        f.view_mut((2 * n, n), (r, n)).copy_from(&c.b_v);
        f.view_mut((2 * n, 2 * n), (r, r)).copy_from(&c.a);
        g.view_mut((2 * n, 0), (r, n)).copy_from(&c.b_y);
        g.view_mut((2 * n, n), (r, n)).copy_from(&c.b_v);
        Self { n, m, held: 2 * n + r, f, g, u_z, u_w }
    }

    /// On time: `Φ x + Γ_e u⁻ + Γ_l u_k`, and `u⁻ ← u_k`.
    fn on_time(&self, hold: &Hold) -> (DMatrix<f64>, DMatrix<f64>) {
        let (n, m, dim) = (self.n, self.m, self.f.nrows());
        let (mut f, mut g) = (self.f.clone(), self.g.clone());
        f.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&hold.phi);
        let block = f.view((0, 0), (2 * n, dim)) + &hold.late * &self.u_z;
        f.view_mut((0, 0), (2 * n, dim)).copy_from(&block);
        let block = f.view((0, self.held), (2 * n, m)) + &hold.early;
        f.view_mut((0, self.held), (2 * n, m)).copy_from(&block);
        g.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&(&hold.late * &self.u_w));
        f.view_mut((self.held, 0), (m, dim)).copy_from(&self.u_z);
        g.view_mut((self.held, 0), (m, 2 * n)).copy_from(&self.u_w);
        (f, g)
    }

    /// Missed: `u⁻` through the whole tick (`hold` of latency 0), and kept.
    fn missed(&self, hold: &Hold) -> (DMatrix<f64>, DMatrix<f64>) {
        let (n, m) = (self.n, self.m);
        let mut f = self.f.clone();
        f.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&hold.phi);
        f.view_mut((0, self.held), (2 * n, m)).copy_from(&hold.late);
        f.view_mut((self.held, self.held), (m, m)).fill_diagonal(1.0);
        (f, self.g.clone())
    }
}

#[cfg(test)]
mod tests;
