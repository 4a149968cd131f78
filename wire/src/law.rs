//! The law a controller file denotes, executable at a fixed tick rate.
//!
//! This is part of the contract, so it lives next to the schema: the
//! designer's nonlinear check, `controller-proc` and the in-process reference
//! loop all evaluate a controller file through [`ControlLaw`], and so agree
//! bit for bit.
//!
//! - PDP, `u_k = -P q_k - D q_{k-N}` with `N = tau * rate` taps (DESIGN.md,
//!   Timing). The delay line is a circular buffer of exactly N samples: read
//!   the oldest, then overwrite it with the newest. (A buffer of N + 1 would
//!   silently add one tick of delay.) It is filled with the first sample it
//!   sees: a constant initial history.
//! - LQR, `u_k = -K [q_k; q'_k]`.
//!
//! [`ControlLaw::command`] does not allocate.

use crate::ControllerFile;

/// What to do with a delay that is not a whole number of ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DelayRounding {
    /// Refuse it ([`LawError::FractionalDelay`]).
    Refuse,
    /// Round to the nearest whole number of ticks (at least one).
    Nearest,
}

/// Why a controller file cannot run at a given rate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LawError {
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
    /// The delay line would be longer than [`MAX_TAPS`].
    #[error("tau = {tau} s is {ticks} ticks at {rate_hz} Hz: the delay line holds at most {MAX_TAPS} ticks")]
    DelayTooLong {
        /// The delay, s.
        tau: f64,
        /// The rate, Hz.
        rate_hz: f64,
        /// `tau * rate`.
        ticks: f64,
    },
    /// The file has neither a `[pdp]` nor an `[lqr]` table.
    #[error("controller file has no law")]
    NoLaw,
}

/// The longest delay line, in ticks (1000 s at 1 kHz; 8 MB per
/// coordinate), so that a mistyped delay is refused rather than exhausting
/// memory.
pub const MAX_TAPS: usize = 1_000_000;

/// A controller file's law with its state (the delay line).
#[derive(Debug, Clone)]
pub struct ControlLaw {
    dof: usize,
    inputs: usize,
    kind: Kind,
}

#[derive(Debug, Clone)]
enum Kind {
    /// P and D row-major (m x n); `history` holds `taps` rows of n.
    Pdp { p: Vec<f64>, d: Vec<f64>, taps: usize, history: Vec<f64>, next: usize, primed: bool },
    /// K row-major (m x 2n).
    Lqr { k: Vec<f64> },
}

impl ControlLaw {
    /// The law of `file` at `rate_hz` ticks per second.
    pub fn new(file: &ControllerFile, rate_hz: f64, rounding: DelayRounding) -> Result<Self, LawError> {
        let (n, m) = (file.dof, file.inputs);
        let kind = match (&file.pdp, &file.lqr) {
            (Some(pdp), _) => {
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
                Kind::Pdp {
                    p: pdp.position_gain.concat(),
                    d: pdp.delayed_gain.concat(),
                    taps,
                    history: vec![0.0; taps * n],
                    next: 0,
                    primed: false,
                }
            }
            (None, Some(lqr)) => Kind::Lqr { k: lqr.state_gain.concat() },
            (None, None) => return Err(LawError::NoLaw),
        };
        Ok(Self { dof: n, inputs: m, kind })
    }

    /// Coordinates n.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Inputs m.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// The delay in ticks (PDP), `None` for LQR.
    pub fn taps(&self) -> Option<usize> {
        match self.kind {
            Kind::Pdp { taps, .. } => Some(taps),
            Kind::Lqr { .. } => None,
        }
    }

    /// Whether the law reads velocities.
    pub fn uses_velocity(&self) -> bool {
        matches!(self.kind, Kind::Lqr { .. })
    }

    /// `u_k` from the sample `(q_k, q'_k)` of this tick, into `u` (m values);
    /// advances the delay line by one tick.
    pub fn command(&mut self, q: &[f64], qd: &[f64], u: &mut [f64]) {
        let (n, m) = (self.dof, self.inputs);
        debug_assert!(q.len() == n && qd.len() == n && u.len() == m);
        match &mut self.kind {
            Kind::Pdp { p, d, taps, history, next, primed } => {
                prime(history, q, primed);
                let delayed = &history[*next * n..(*next + 1) * n];
                for i in 0..m {
                    let row = i * n..(i + 1) * n;
                    u[i] = -dot(&p[row.clone()], q) - dot(&d[row], delayed);
                }
                history[*next * n..(*next + 1) * n].copy_from_slice(q);
                *next = (*next + 1) % *taps;
            }
            Kind::Lqr { k } => {
                for i in 0..m {
                    let row = &k[i * 2 * n..(i + 1) * 2 * n];
                    u[i] = -(dot(&row[..n], q) + dot(&row[n..], qd));
                }
            }
        }
    }

    /// Records `q` for `ticks` ticks without commanding: the ticks whose
    /// samples never arrived are held at the last known value, so the delay
    /// stays `N` ticks of time.
    pub fn hold(&mut self, q: &[f64], ticks: u64) {
        let n = self.dof;
        if let Kind::Pdp { taps, history, next, primed, .. } = &mut self.kind {
            prime(history, q, primed);
            for _ in 0..ticks.min(*taps as u64) {
                history[*next * n..(*next + 1) * n].copy_from_slice(q);
                *next = (*next + 1) % *taps;
            }
        }
    }
}

/// Fills the delay line with the first sample (constant initial history).
fn prime(history: &mut [f64], q: &[f64], primed: &mut bool) {
    if !*primed {
        for row in history.chunks_exact_mut(q.len()) {
            row.copy_from_slice(q);
        }
        *primed = true;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pdp(tau_s: f64) -> ControllerFile {
        let text = format!(
            "plant = \"x\"\ndof = 1\ninputs = 1\n[pdp]\ntau_s = {tau_s:?}\nposition_gain = [[2.0]]\ndelayed_gain = [[10.0]]\n"
        );
        ControllerFile::from_toml_str("c.toml", &text).expect("valid")
    }

    /// An impulse in q reaches the delayed term after exactly N ticks.
    #[test]
    fn delay_line_has_exactly_n_taps() {
        let mut law = ControlLaw::new(&pdp(0.003), 1000.0, DelayRounding::Refuse).expect("law");
        assert_eq!(law.taps(), Some(3));
        let mut u = [0.0];
        let qs = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let mut out = Vec::new();
        for q in qs {
            law.command(&[q], &[0.0], &mut u);
            out.push(u[0]);
        }
        // -2 q_k - 10 q_{k-3}: the impulse at k = 1 shows at k = 4.
        assert_eq!(out, vec![0.0, -2.0, 0.0, 0.0, -10.0, 0.0]);
    }

    #[test]
    fn history_starts_constant_and_gaps_are_held() {
        let mut law = ControlLaw::new(&pdp(0.002), 1000.0, DelayRounding::Refuse).expect("law");
        let mut u = [0.0];
        law.command(&[1.0], &[0.0], &mut u);
        assert_eq!(u[0], -12.0); // history primed with q_0 = 1
        law.hold(&[5.0], 1); // tick 1 lost: held at 5
        law.command(&[0.0], &[0.0], &mut u); // tick 2 reads q_0
        assert_eq!(u[0], -10.0);
        law.command(&[0.0], &[0.0], &mut u); // tick 3 reads the held tick 1
        assert_eq!(u[0], -50.0);
    }

    #[test]
    fn fractional_delay_is_refused_unless_rounding() {
        let err = ControlLaw::new(&pdp(0.0025), 1000.0, DelayRounding::Refuse).expect_err("2.5 ticks");
        assert!(matches!(err, LawError::FractionalDelay { .. }), "{err}");
        let law = ControlLaw::new(&pdp(0.0026), 1000.0, DelayRounding::Nearest).expect("rounded");
        assert_eq!(law.taps(), Some(3));
    }

    /// A mistyped delay (a year, or 1e300 s) is refused before the delay
    /// line is allocated; the longest allowed one is built.
    #[test]
    fn a_delay_line_beyond_max_taps_is_refused() {
        for tau in [3.15e7, 1e300] {
            for rounding in [DelayRounding::Refuse, DelayRounding::Nearest] {
                let err = ControlLaw::new(&pdp(tau), 1000.0, rounding).expect_err("too long");
                assert!(matches!(err, LawError::DelayTooLong { .. }), "{err}");
            }
        }
        let longest = ControlLaw::new(&pdp(MAX_TAPS as f64 / 1000.0), 1000.0, DelayRounding::Refuse).expect("law");
        assert_eq!(longest.taps(), Some(MAX_TAPS));
    }

    #[test]
    fn lqr_reads_positions_and_velocities() {
        let text = "plant = \"x\"\ndof = 1\ninputs = 1\n[lqr]\nstate_gain = [[3.0, 4.0]]\n";
        let file = ControllerFile::from_toml_str("c.toml", text).expect("valid");
        let mut law = ControlLaw::new(&file, 1000.0, DelayRounding::Refuse).expect("law");
        let mut u = [0.0];
        law.command(&[1.0], &[0.5], &mut u);
        assert_eq!(u[0], -5.0);
        assert!(law.uses_velocity() && law.taps().is_none());
    }
}
