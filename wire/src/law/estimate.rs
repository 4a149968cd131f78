//! Where an LQR law's state `x_k = [q_k; q'_k]` comes from: the sensor, or
//! the positions alone (DESIGN.md, "Controllers that see positions only").
//!
//! With `h` the tick and `e` the ticks since the last sample (1, or more
//! after lost samples):
//! - **difference**: `q'_k = (y_k - y_j) / (e h)`;
//! - **filtered derivative** `s / (T s + 1)` with its pole matched at the
//!   tick, `a = exp(-h / T)`: `v_k = a^e v_j + (1 - a^e) (y_k - y_j) / (e h)`
//!   (the filter's exact response to the constant slope over the ticks
//!   that passed; for `e = 1` the usual `a v_{k-1} + (1 - a) Δy / h`);
//! - **Kalman filter** (current-estimator form): `x̄ = Φ x̂ + Γ u` through
//!   each tick, with `u` the last command sent, then the update
//!   `x̂_k = x̄_k + L (y_k - [I 0] x̄_k)` at the sample; it starts from
//!   `x̂_0 = [y_0; 0]`.
//!
//! At the first sample the velocity estimates are zero.

use super::LawError;
use crate::LqrLaw;

/// The state estimate of an LQR law.
#[derive(Debug, Clone)]
pub(super) struct Estimator {
    /// `[q; q']`, the estimate of the last tick.
    x: Vec<f64>,
    /// Ticks since the last sample (0: none yet).
    elapsed: u64,
    period_s: f64,
    source: Source,
}

#[derive(Debug, Clone)]
enum Source {
    Sensor,
    Difference,
    Filtered { a: f64 },
    Kalman(Box<Kalman>),
}

/// Φ (2n x 2n), Γ (2n x m), L (2n x n) row-major; scratch for the prediction.
#[derive(Debug, Clone)]
struct Kalman {
    phi: Vec<f64>,
    gamma: Vec<f64>,
    gain: Vec<f64>,
    u_sent: Vec<f64>,
    predicted: Vec<f64>,
}

impl Estimator {
    pub(super) fn new(lqr: &LqrLaw, n: usize, m: usize, rate_hz: f64) -> Result<Self, LawError> {
        let period_s = 1.0 / rate_hz;
        let source = match (&lqr.filtered_derivative, &lqr.kalman) {
            (Some(f), _) => Source::Filtered { a: (-period_s / f.time_constant_s).exp() },
            (None, Some(k)) => {
                if (k.rate_hz - rate_hz).abs() > 1e-9 * rate_hz {
                    return Err(LawError::RateMismatch { designed_hz: k.rate_hz, rate_hz });
                }
                Source::Kalman(Box::new(Kalman {
                    phi: k.transition.concat(),
                    gamma: k.input.concat(),
                    gain: k.gain.concat(),
                    u_sent: vec![0.0; m],
                    predicted: vec![0.0; 2 * n],
                }))
            }
            (None, None) => Source::Sensor,
        };
        Ok(Self { x: vec![0.0; 2 * n], elapsed: 0, period_s, source })
    }

    pub(super) fn reads_velocity(&self) -> bool {
        matches!(self.source, Source::Sensor)
    }

    /// From the sensor's velocities to backward differences.
    pub(super) fn difference(&mut self) {
        self.source = Source::Difference;
    }

    /// The estimate at the sample `(y, v)` of the next tick.
    pub(super) fn update(&mut self, y: &[f64], v: &[f64]) -> &[f64] {
        let n = y.len();
        let e = self.elapsed;
        self.elapsed = 1;
        if let Source::Kalman(kalman) = &mut self.source {
            if e == 0 {
                self.x[..n].copy_from_slice(y);
                self.x[n..].fill(0.0);
            } else {
                for _ in 0..e {
                    kalman.predict(&mut self.x);
                }
                kalman.correct(&mut self.x, y);
            }
            return &self.x;
        }
        let span_s = e as f64 * self.period_s;
        let (q, qd) = self.x.split_at_mut(n);
        match self.source {
            Source::Sensor => qd.copy_from_slice(v),
            _ if e == 0 => qd.fill(0.0),
            Source::Difference => {
                for i in 0..n {
                    qd[i] = (y[i] - q[i]) / span_s;
                }
            }
            Source::Filtered { a } => {
                let decay = a.powf(e as f64);
                for i in 0..n {
                    qd[i] = decay * qd[i] + (1.0 - decay) * (y[i] - q[i]) / span_s;
                }
            }
            Source::Kalman(_) => unreachable!("handled above"),
        }
        q.copy_from_slice(y);
        &self.x
    }

    /// The command sent at this tick (the Kalman filter predicts with it).
    pub(super) fn sent(&mut self, u: &[f64]) {
        if let Source::Kalman(k) = &mut self.source {
            k.u_sent.copy_from_slice(u);
        }
    }

    /// `ticks` ticks without a sample.
    pub(super) fn skip(&mut self, ticks: u64) {
        if self.elapsed > 0 {
            self.elapsed = self.elapsed.saturating_add(ticks);
        }
    }
}

impl Kalman {
    /// `x ← Φ x + Γ u_sent`.
    fn predict(&mut self, x: &mut [f64]) {
        let (dim, m) = (x.len(), self.u_sent.len());
        for i in 0..dim {
            self.predicted[i] = super::dot(&self.phi[i * dim..(i + 1) * dim], x)
                + super::dot(&self.gamma[i * m..(i + 1) * m], &self.u_sent);
        }
        x.copy_from_slice(&self.predicted);
    }

    /// `x ← x + L (y - x[..n])`.
    fn correct(&mut self, x: &mut [f64], y: &[f64]) {
        let n = y.len();
        for i in 0..n {
            self.predicted[i] = y[i] - x[i]; // the innovation, in scratch
        }
        for i in 0..x.len() {
            x[i] += super::dot(&self.gain[i * n..(i + 1) * n], &self.predicted[..n]);
        }
    }
}
