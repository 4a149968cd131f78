//! The controller's per-tick step: a controller file's law
//! ([`wire::law::ControlLaw`]: PDP with its exact delay line, or LQR with
//! its state from the sensor or estimated from the positions) applied to
//! each sensor sample. `main` only does the bus; the in-process reference
//! loop calls [`Controller::step`] directly.

use bus::message::{Command, MAX_INPUTS, StateSample};
use wire::law::{ControlLaw, LawError};

/// Where a plain LQR law's velocities come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Velocity {
    /// The sensor sample's velocities (noisy when velocity noise is on).
    Sensor,
    /// A backward difference of the sensor positions,
    /// `(q_k - q_{k-1}) / (ticks / rate)`; zero at the first sample.
    Difference,
}

impl Velocity {
    /// `law` with its velocities from this source.
    pub fn apply(self, law: ControlLaw) -> Result<ControlLaw, LawError> {
        match self {
            Velocity::Sensor => Ok(law),
            Velocity::Difference => law.differencing(),
        }
    }
}

/// The controller: the law, and the sequence of the samples it has seen.
#[derive(Debug, Clone)]
pub struct Controller {
    law: ControlLaw,
    last_seq: Option<u64>,
    gaps: u64,
    lost: u64,
}

impl Controller {
    /// The controller running `law`.
    pub fn new(law: ControlLaw) -> Self {
        Self { law, last_seq: None, gaps: 0, lost: 0 }
    }

    /// The command answering `sample`, or `None` for a sample of another
    /// size, one that is not newer than the last one, or one that ends the
    /// run. Lost ticks (a jump in `seq`) are ticks without a sample for the
    /// law ([`ControlLaw::lost`]), and counted.
    pub fn step(&mut self, sample: &StateSample) -> Option<Command> {
        if sample.dof as usize != self.law.dof() {
            return None; // not this plant's sample
        }
        if let Some(seq) = self.last_seq {
            if sample.seq <= seq {
                return None;
            }
            let skipped = sample.seq - seq - 1;
            if skipped > 0 {
                self.gaps += 1;
                self.lost += skipped;
                self.law.lost(skipped);
            }
        }
        if sample.is_end_of_run() {
            return None;
        }
        self.last_seq = Some(sample.seq);
        let mut u = [0.0; MAX_INPUTS];
        let m = self.law.inputs();
        self.law.command(sample.positions(), sample.velocities(), &mut u[..m]);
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

    fn controller(velocity: Velocity, saturation: Option<f64>) -> Controller {
        Controller::new(velocity.apply(lqr()).expect("plain LQR").saturating(saturation))
    }

    /// u = -q': with `Difference` the velocity is the backward difference
    /// over the ticks that actually passed.
    #[test]
    fn difference_velocity_spans_lost_ticks() {
        let mut c = controller(Velocity::Difference, None);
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
        let mut c = controller(Velocity::Sensor, Some(2.0));
        let cmd = c.step(&StateSample::new(0, 0, &[1.0], &[5.0])).expect("cmd");
        assert_eq!((cmd.seq, cmd.input()), (0, &[-2.0][..]));
        let mut end = StateSample::new(1, 1, &[1.0], &[0.0]);
        end.flags = bus::message::FLAG_END_OF_RUN;
        assert!(c.step(&end).is_none(), "the end-of-run sample is not answered");
    }
}
