//! The controller's per-tick step: a controller file's law
//! ([`wire::law::ControlLaw`], PDP with its exact delay line or LQR) applied
//! to each sensor sample, with the velocity estimate and input saturation
//! around it. `main` only does the bus; the in-process reference loop calls
//! [`Controller::step`] directly.

use wire::bus::message::{Command, MAX_COORDINATES, MAX_INPUTS, StateSample};
use wire::law::ControlLaw;

/// Where an LQR law's velocities come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Velocity {
    /// The sensor sample's velocities (noisy when velocity noise is on).
    Sensor,
    /// A backward difference of the sensor positions,
    /// `(q_k - q_{k-1}) / (ticks / rate)`; zero at the first sample.
    Difference,
}

/// The controller: law, velocity source, optional saturation.
#[derive(Debug, Clone)]
pub struct Controller {
    law: ControlLaw,
    velocity: Velocity,
    saturation: Option<f64>,
    period_s: f64,
    last: Option<(u64, [f64; MAX_COORDINATES])>,
    gaps: u64,
    lost: u64,
}

impl Controller {
    /// `law` at `rate_hz`, velocities from `velocity`, `|u_i| <= saturation`.
    pub fn new(law: ControlLaw, rate_hz: f64, velocity: Velocity, saturation: Option<f64>) -> Self {
        Self { law, velocity, saturation, period_s: 1.0 / rate_hz, last: None, gaps: 0, lost: 0 }
    }

    /// The command answering `sample`, or `None` for a sample of another
    /// size, one that is not newer than the last one, or one that ends the
    /// run. Lost ticks (a jump in
    /// `seq`) are held at the last sample, so the delay stays `N` ticks of
    /// time, and counted.
    pub fn step(&mut self, sample: &StateSample) -> Option<Command> {
        let n = self.law.dof();
        if sample.dof as usize != n {
            return None; // not this plant's sample
        }
        let q = sample.positions();
        let ticks = match self.last {
            Some((seq, _)) if sample.seq <= seq => return None,
            Some((seq, last_q)) => {
                let ticks = sample.seq - seq;
                if ticks > 1 {
                    self.gaps += 1;
                    self.lost += ticks - 1;
                    self.law.hold(&last_q[..n], ticks - 1);
                }
                ticks
            }
            None => 0,
        };
        if sample.is_end_of_run() {
            return None;
        }
        let mut qd = [0.0; MAX_COORDINATES];
        match (self.velocity, self.last) {
            (Velocity::Sensor, _) => qd[..n].copy_from_slice(sample.velocities()),
            (Velocity::Difference, Some((_, last_q))) => {
                let dt = ticks as f64 * self.period_s;
                for i in 0..n {
                    qd[i] = (q[i] - last_q[i]) / dt;
                }
            }
            (Velocity::Difference, None) => {}
        }
        let mut last_q = [0.0; MAX_COORDINATES];
        last_q[..n].copy_from_slice(q);
        self.last = Some((sample.seq, last_q));
        let mut u = [0.0; MAX_INPUTS];
        let m = self.law.inputs();
        self.law.command(q, &qd[..n], &mut u[..m]);
        if let Some(limit) = self.saturation {
            for v in &mut u[..m] {
                *v = v.clamp(-limit, limit);
            }
        }
        Some(Command::answering(sample, &u[..m]))
    }

    /// How many jumps in `seq` it has seen.
    pub fn gaps(&self) -> u64 {
        self.gaps
    }

    /// How many ticks those jumps skipped.
    pub fn lost(&self) -> u64 {
        self.lost
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wire::ControllerFile;
    use wire::law::DelayRounding;

    fn lqr() -> ControlLaw {
        let text = "plant = \"x\"\ndof = 1\ninputs = 1\n[lqr]\nstate_gain = [[0.0, 1.0]]\n";
        let file = ControllerFile::from_toml_str("c.toml", text).expect("valid");
        ControlLaw::new(&file, 100.0, DelayRounding::Refuse).expect("law")
    }

    /// u = -q': with `Difference` the velocity is the backward difference
    /// over the ticks that actually passed.
    #[test]
    fn difference_velocity_spans_lost_ticks() {
        let mut c = Controller::new(lqr(), 100.0, Velocity::Difference, None);
        let s = |seq: u64, q: f64| StateSample::new(seq, seq * 10_000_000, &[q], &[99.0]);
        assert_eq!(c.step(&s(0, 1.0)).expect("cmd").input(), &[-0.0]);
        assert_eq!(c.step(&s(1, 1.5)).expect("cmd").input(), &[-50.0]);
        assert_eq!(c.step(&s(3, 2.5)).expect("cmd").input(), &[-50.0]);
        assert_eq!((c.gaps(), c.lost()), (1, 1));
        assert!(c.step(&s(3, 9.0)).is_none(), "a repeated tick is not answered");
        assert!(
            c.step(&StateSample::new(4, 4_000_000, &[1.0, 2.0], &[0.0, 0.0])).is_none(),
            "a sample of another size"
        );
    }

    #[test]
    fn sensor_velocity_and_saturation() {
        let mut c = Controller::new(lqr(), 100.0, Velocity::Sensor, Some(2.0));
        let cmd = c.step(&StateSample::new(0, 0, &[1.0], &[5.0])).expect("cmd");
        assert_eq!((cmd.seq, cmd.input()), (0, &[-2.0][..]));
        let mut end = StateSample::new(1, 1, &[1.0], &[0.0]);
        end.flags = wire::bus::message::FLAG_END_OF_RUN;
        assert!(c.step(&end).is_none(), "the end-of-run sample is not answered");
    }
}
