//! PDP, `u_k = -P q_k - D q_{k-N}`: the delay line is a circular buffer of
//! exactly N samples: read the oldest, then overwrite it with the newest.
//! (A buffer of N + 1 would silently add one tick of delay.) It is filled
//! with the first sample it sees: a constant initial history.

use super::{DelayRounding, LawError, MAX_TAPS, dot};
use crate::PdpLaw;

/// P and D row-major (m x n); `history` holds `taps` rows of n.
#[derive(Debug, Clone)]
pub(super) struct DelayLine {
    p: Vec<f64>,
    d: Vec<f64>,
    n: usize,
    taps: usize,
    history: Vec<f64>,
    next: usize,
    primed: bool,
}

impl DelayLine {
    pub(super) fn new(pdp: &PdpLaw, n: usize, rate_hz: f64, rounding: DelayRounding) -> Result<Self, LawError> {
        let ticks = pdp.tau_s * rate_hz;
        let whole = ticks.round().max(1.0);
        let fractional = (ticks - whole).abs() > 1e-6 * ticks.max(1.0);
        if !(whole <= MAX_TAPS as f64) {
            return Err(LawError::DelayTooLong { tau: pdp.tau_s, rate_hz, ticks });
        }
        if fractional && rounding == DelayRounding::Refuse {
            return Err(LawError::FractionalDelay { tau: pdp.tau_s, rate_hz, ticks });
        }
        let taps = whole as usize;
        Ok(Self {
            p: pdp.position_gain.concat(),
            d: pdp.delayed_gain.concat(),
            n,
            taps,
            history: vec![0.0; taps * n],
            next: 0,
            primed: false,
        })
    }

    pub(super) fn taps(&self) -> usize {
        self.taps
    }

    pub(super) fn command(&mut self, q: &[f64], u: &mut [f64]) {
        let n = self.n;
        self.prime(q);
        let delayed = &self.history[self.next * n..(self.next + 1) * n];
        for (i, ui) in u.iter_mut().enumerate() {
            let row = i * n..(i + 1) * n;
            *ui = -dot(&self.p[row.clone()], q) - dot(&self.d[row], delayed);
        }
        self.push_at_next(q);
    }

    /// `ticks` ticks held at the newest sample (nothing before the first).
    pub(super) fn hold(&mut self, ticks: u64) {
        if !self.primed {
            return;
        }
        let n = self.n;
        let newest = (self.next + self.taps - 1) % self.taps;
        for _ in 0..ticks.min(self.taps as u64) {
            self.history.copy_within(newest * n..(newest + 1) * n, self.next * n);
            self.next = (self.next + 1) % self.taps;
        }
    }

    fn push_at_next(&mut self, q: &[f64]) {
        let n = self.n;
        self.history[self.next * n..(self.next + 1) * n].copy_from_slice(q);
        self.next = (self.next + 1) % self.taps;
    }

    fn prime(&mut self, q: &[f64]) {
        if !self.primed {
            for row in self.history.chunks_exact_mut(q.len()) {
                row.copy_from_slice(q);
            }
            self.primed = true;
        }
    }
}
