//! The steady-state covariance of a PDP or LQR loop under band-limited
//! sensor noise, from the frequency response of the delayed closed loop:
//! `Σ = (1/2π) ∫ H(iω) S(ω) H(iω)ᴴ dω` (oracle O9 of the delay-methods
//! reference, extended to multi-DOF loops). This is the analytic prediction
//! beside which the noise benchmark prints its measured RMS.
//!
//! The loop is the one the stack runs at one tick of `h` seconds:
//!
//! - **Sensor:** `y = q + n`, and for a velocity sensor `v = q' + m`, where
//!   `n` and `m` are band-limited white noise (noise-proc): independent
//!   samples of variance `P / Ts` held for `Ts`. Their spectrum (two-sided)
//!   is `P sinc²(ω Ts / 2)`, which integrates to exactly `P / Ts`.
//! - **Controller:** `u = -Σ_j A_j y(t - d_j) - V v(t)` ([`Feedback`]). PDP is
//!   `A = (P, D)` at delays `(0, τ)`; LQR with a velocity sensor is
//!   `A_0 = K_q`, `V = K_v`; LQR with backward-differenced positions
//!   `(y_k - y_{k-1}) / h` is `A = (K_q + K_v / h, -K_v / h)` at `(0, h)`.
//! - **Plant:** `M q'' + C q' + K q = B u(t - h/2)`. The zero-order hold is
//!   modelled as half a tick of delay, which is exact to `O(h²)` (reference
//!   §3, "Sampling"): at 1 kHz a relative error of order `(ω h)² ≈ 1e-4`
//!   for the pendulum's loops. Checked against the exact discrete-time
//!   model of the sampled loop (`tests/noise_covariance.rs`): positions
//!   within 2e-4 and inputs within 1% for PDP, LQR and differenced LQR.
//!   Velocities are as good except under differencing, whose noise reaches
//!   the plant up to the Nyquist frequency, where the half-tick model of
//!   the hold fails (33% low).
//!
//! With `G(s) = Σ_j A_j e^{-s d_j} + s V` and `Δ(s) = M s² + C s + K + B
//! e^{-s h/2} G(s)`, the noise `w = [n; m]` drives `q = H_q w` with
//! `H_q = -Δ⁻¹ B e^{-s h/2} [Σ_j A_j e^{-s d_j}, V]`, and the commands the
//! controller sends are `u = -G H_q w - G_w w`. The part `G_w S G_wᴴ` of the
//! input spectrum does not decay; its integral is taken in closed form
//! (`Σ_jl A_j P A_lᵀ tri((d_j - d_l) / Ts) / Ts + V P_v Vᵀ / Ts`, the
//! discrete autocorrelation of the held noise), the rest by adaptive
//! quadrature over `[0, ∞)`.

mod quadrature;

use models::LinearPlant;
use nalgebra::{Complex, DMatrix, DVector};
use wire::ControllerFile;

use crate::closed_loop::gain_matrix as matrix;
use crate::spectrum::{Dde, SpectrumError, SpectrumOptions, rightmost};

type C64 = Complex<f64>;

/// Relative accuracy of the frequency integrals.
const REL_TOL: f64 = 1e-9;

/// The controller's output as a function of what it reads:
/// `u = -Σ_j A_j y(t - d_j) - V v(t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Feedback {
    /// `(d_j, A_j)`: delay in seconds (>= 0) and gain (m x n) on the
    /// measured positions.
    pub position: Vec<(f64, DMatrix<f64>)>,
    /// `V` (m x n) on the measured velocities, when a velocity sensor is read.
    pub velocity: Option<DMatrix<f64>>,
}

impl Feedback {
    /// The canonical PDP law `u = -P q(t) - D q(t - τ)`.
    pub fn pdp(p: &DMatrix<f64>, d: &DMatrix<f64>, tau: f64) -> Self {
        Self { position: vec![(0.0, p.clone()), (tau, d.clone())], velocity: None }
    }

    /// LQR `u = -K [q; q']` (K is m x 2n) reading a velocity sensor.
    pub fn lqr(k: &DMatrix<f64>) -> Self {
        let n = k.ncols() / 2;
        Self { position: vec![(0.0, k.columns(0, n).into())], velocity: Some(k.columns(n, n).into()) }
    }

    /// The law of a controller file; LQR reads a velocity sensor, or
    /// differences positions over `differenced` seconds when that is given.
    ///
    /// # Errors
    ///
    /// [`NoiseError::NoLaw`] if the file has neither law.
    pub fn of_controller(file: &ControllerFile, differenced: Option<f64>) -> Result<Self, NoiseError> {
        match (&file.pdp, &file.lqr, differenced) {
            (Some(pdp), _, _) => Ok(Self::pdp(&matrix(&pdp.position_gain), &matrix(&pdp.delayed_gain), pdp.tau_s)),
            (None, Some(lqr), None) => Ok(Self::lqr(&matrix(&lqr.state_gain))),
            (None, Some(lqr), Some(tick)) => Ok(Self::lqr_differenced(&matrix(&lqr.state_gain), tick)),
            (None, None, _) => Err(NoiseError::NoLaw),
        }
    }

    /// LQR with the velocity from backward differences of the measured
    /// positions over one tick of `tick_s` seconds.
    pub fn lqr_differenced(k: &DMatrix<f64>, tick_s: f64) -> Self {
        let n = k.ncols() / 2;
        let kv = k.columns(n, n) / tick_s;
        Self { position: vec![(0.0, k.columns(0, n) + &kv), (tick_s, -kv)], velocity: None }
    }
}

/// Band-limited white noise on the sensor (noise-proc's convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Power (spectral height) on each measured position, rad²·s.
    pub position_power: f64,
    /// Power on each measured velocity, (rad/s)²·s.
    pub velocity_power: f64,
    /// Each sample is held for this long, s (> 0).
    pub sample_time_s: f64,
}

/// Steady-state covariances of the linearized loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Covariance {
    /// Of q, n x n.
    pub position: DMatrix<f64>,
    /// Of q', n x n.
    pub velocity: DMatrix<f64>,
    /// Of the commands u_k, m x m.
    pub input: DMatrix<f64>,
}

impl Covariance {
    /// RMS of each coordinate, `sqrt(Σ_ii)`.
    pub fn position_rms(&self) -> Vec<f64> {
        rms(&self.position)
    }

    /// RMS of each velocity.
    pub fn velocity_rms(&self) -> Vec<f64> {
        rms(&self.velocity)
    }

    /// RMS of each input.
    pub fn input_rms(&self) -> Vec<f64> {
        rms(&self.input)
    }
}

fn rms(m: &DMatrix<f64>) -> Vec<f64> {
    m.diagonal().iter().map(|v| v.max(0.0).sqrt()).collect()
}

/// Why there is no steady state to predict.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoiseError {
    /// The loop (with the hold's half-tick delay) is not asymptotically stable.
    #[error("the loop is not asymptotically stable (rightmost root {abscissa:.4} s^-1): no steady state")]
    Unstable {
        /// Real part of the rightmost root.
        abscissa: f64,
    },
    /// The input delay is negative or not finite.
    #[error("input delay {0} s: must be finite and >= 0")]
    InputDelay(f64),
    /// The noise sample time is not positive and finite.
    #[error("noise sample time {0} s: must be positive and finite")]
    SampleTime(f64),
    /// The mass matrix is singular.
    #[error("the mass matrix is singular")]
    SingularMass,
    /// The controller file has no law.
    #[error("controller file has no law")]
    NoLaw,
    /// The spectrum of the loop could not be computed.
    #[error(transparent)]
    Spectrum(#[from] SpectrumError),
}

/// The steady-state covariance of `plant` under `feedback` and `noise`, with
/// the commands reaching the plant `input_delay_s` after the sample they
/// answer: half a tick for a zero-order hold (`tick / 2`), plus whatever
/// latency the computation and transport add (0 for a continuous controller).
///
/// # Errors
///
/// [`NoiseError::Unstable`] if the loop has no steady state, and the input
/// errors of [`NoiseError`].
pub fn covariance(
    plant: &LinearPlant,
    feedback: &Feedback,
    noise: &SensorNoise,
    input_delay_s: f64,
) -> Result<Covariance, NoiseError> {
    let ts = noise.sample_time_s;
    if !(ts.is_finite() && ts > 0.0) {
        return Err(NoiseError::SampleTime(ts));
    }
    if !(input_delay_s.is_finite() && input_delay_s >= 0.0) {
        return Err(NoiseError::InputDelay(input_delay_s));
    }
    let hold = input_delay_s;
    let dde = loop_dde(plant, feedback, hold)?;
    let spectrum = rightmost(&dde, 0.0, &SpectrumOptions::default())?;
    if spectrum.abscissa() >= 0.0 {
        return Err(NoiseError::Unstable { abscissa: spectrum.abscissa() });
    }
    let (n, m) = (plant.dof(), plant.inputs());
    let powers = channel_powers(feedback, noise, n);
    let integrand = |omega: f64| spectral_density(plant, feedback, &powers, ts, hold, omega);
    // Features sit near the loop's natural frequencies; the held noise's
    // spectrum is negligible a thousand lobes beyond 2π / Ts.
    let scale = spectrum.roots.iter().map(|r| r.s.norm()).fold(1.0, f64::max);
    let cutoff = 2000.0 * std::f64::consts::PI / ts;
    let integral = quadrature::half_line(&integrand, scale, cutoff, REL_TOL) / std::f64::consts::PI;
    let block = |offset: usize, k: usize| {
        let m = DMatrix::from_column_slice(k, k, &integral.as_slice()[offset..offset + k * k]);
        (&m + m.transpose()) / 2.0
    };
    Ok(Covariance {
        position: block(0, n),
        velocity: block(n * n, n),
        input: block(2 * n * n, m) + held_noise_through_gains(feedback, noise),
    })
}

/// The first-order form `x = [q; q']` of the loop, each gain delayed by its
/// own delay plus the hold's.
fn loop_dde(plant: &LinearPlant, feedback: &Feedback, hold: f64) -> Result<Dde, NoiseError> {
    let n = plant.dof();
    let lu = plant.mass.clone().lu();
    let solve = |a: &DMatrix<f64>| lu.solve(a).ok_or(NoiseError::SingularMass);
    let mut a0 = DMatrix::zeros(2 * n, 2 * n);
    a0.view_mut((0, n), (n, n)).fill_diagonal(1.0);
    a0.view_mut((n, 0), (n, n)).copy_from(&-solve(&plant.stiffness)?);
    a0.view_mut((n, n), (n, n)).copy_from(&-solve(&plant.damping)?);
    let mut delayed: Vec<(f64, DMatrix<f64>)> = Vec::new();
    let mut add = |delay: f64, column: usize, gain: &DMatrix<f64>| -> Result<(), NoiseError> {
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((n, column), (n, n)).copy_from(&-solve(&(&plant.input * gain))?);
        match delayed.iter_mut().find(|(d, _)| *d == delay) {
            Some((_, existing)) => *existing += a,
            None => delayed.push((delay, a)),
        }
        Ok(())
    };
    for (d, a) in &feedback.position {
        add(d + hold, 0, a)?;
    }
    if let Some(v) = &feedback.velocity {
        add(hold, n, v)?;
    }
    if let Some(i) = delayed.iter().position(|(d, _)| *d == 0.0) {
        a0 += delayed.swap_remove(i).1;
    }
    Ok(Dde { a0, delayed })
}

/// The power of each noise channel `w = [n; m]` (m only with a velocity sensor).
fn channel_powers(feedback: &Feedback, noise: &SensorNoise, n: usize) -> Vec<f64> {
    let velocity = if feedback.velocity.is_some() { n } else { 0 };
    (0..n).map(|_| noise.position_power).chain((0..velocity).map(|_| noise.velocity_power)).collect()
}

/// `G_q(s) = Σ_j A_j e^{-s d_j}` at `s`.
fn position_gain(feedback: &Feedback, s: C64) -> DMatrix<C64> {
    let (m, n) = feedback.position[0].1.shape();
    feedback.position.iter().fold(DMatrix::zeros(m, n), |acc, (d, a)| acc + a.map(C64::from) * (-s * *d).exp())
}

/// The real parts of `H_q S H_qᴴ`, `s² H_q S H_qᴴ` and the decaying part of
/// the input spectrum at `ω`, stacked column-major into one vector.
fn spectral_density(
    plant: &LinearPlant,
    feedback: &Feedback,
    powers: &[f64],
    ts: f64,
    hold: f64,
    omega: f64,
) -> DVector<f64> {
    let (n, m) = (plant.dof(), plant.inputs());
    let s = C64::new(0.0, omega);
    let complex = |a: &DMatrix<f64>| a.map(C64::from);
    let gq = position_gain(feedback, s);
    let (loop_gain, noise_gain) = match &feedback.velocity {
        Some(v) => (
            &gq + complex(v) * s,
            DMatrix::from_fn(m, 2 * n, |i, j| if j < n { gq[(i, j)] } else { C64::from(v[(i, j - n)]) }),
        ),
        None => (gq.clone(), gq),
    };
    let b = complex(&plant.input) * (-s * hold).exp();
    let delta =
        complex(&plant.mass) * (s * s) + complex(&plant.damping) * s + complex(&plant.stiffness) + &b * &loop_gain;
    let h_q = -delta
        .lu()
        .solve(&(&b * &noise_gain))
        .unwrap_or_else(|| DMatrix::from_element(n, powers.len(), C64::from(f64::NAN)));
    let sinc = if omega == 0.0 { 1.0 } else { (omega * ts / 2.0).sin() / (omega * ts / 2.0) };
    let weight = DMatrix::from_diagonal(&DVector::from_iterator(
        powers.len(),
        powers.iter().map(|p| C64::from(p * sinc * sinc)),
    ));
    let y = -&loop_gain * &h_q;
    let quadratic = |a: &DMatrix<C64>, b: &DMatrix<C64>| (a * &weight * b.adjoint()).map(|z| z.re);
    let position = quadratic(&h_q, &h_q);
    let velocity = &position * (omega * omega);
    let input = quadratic(&y, &y) - quadratic(&y, &noise_gain) - quadratic(&noise_gain, &y);
    DVector::from_iterator(2 * n * n + m * m, position.iter().chain(velocity.iter()).chain(input.iter()).copied())
}

/// `(1/2π) ∫ G_w S G_wᴴ dω` in closed form: the held noise's autocorrelation
/// at lag `Δ` is `P tri(Δ / Ts) / Ts`, with `tri(x) = max(0, 1 - |x|)`.
fn held_noise_through_gains(feedback: &Feedback, noise: &SensorNoise) -> DMatrix<f64> {
    let ts = noise.sample_time_s;
    let tri = |lag: f64| (1.0 - (lag / ts).abs()).max(0.0);
    let mut total = feedback.velocity.as_ref().map_or_else(
        || DMatrix::zeros(feedback.position[0].1.nrows(), feedback.position[0].1.nrows()),
        |v| v * v.transpose() * (noise.velocity_power / ts),
    );
    for (dj, aj) in &feedback.position {
        for (dl, al) in &feedback.position {
            total += aj * al.transpose() * (noise.position_power * tri(dj - dl) / ts);
        }
    }
    total
}

#[cfg(test)]
mod tests;
