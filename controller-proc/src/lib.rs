//! The controller's per-tick step: a controller file's law
//! ([`wire::law::ControlLaw`]: PDP with its exact delay line, or LQR with
//! its state from the sensor or estimated from the positions) applied to
//! each sensor sample. `main` only does the bus; the in-process reference
//! loop calls [`Controller::step`] directly.

use bus::message::{OwnedCommand, StateSample};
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

    /// Writes the command answering `sample` into `command` (its buffer
    /// sized to the law's inputs, once) and returns true; false for a
    /// sample of another size, one that is not newer than the last one, or
    /// one that ends the run. Lost ticks (a jump in `seq`) are ticks without
    /// a sample for the law ([`ControlLaw::lost`]), and counted.
    pub fn step(&mut self, sample: &StateSample<'_>, command: &mut OwnedCommand) -> bool {
        if !sample.is_of(self.law.dof()) {
            return false; // not this plant's sample
        }
        if let Some(seq) = self.last_seq {
            if sample.seq <= seq {
                return false;
            }
            let skipped = sample.seq - seq - 1;
            if skipped > 0 {
                self.gaps += 1;
                self.lost += skipped;
                self.law.lost(skipped);
            }
        }
        if sample.is_end_of_run() {
            return false;
        }
        self.last_seq = Some(sample.seq);
        command.values.resize(self.law.inputs(), 0.0);
        command.answer(sample, |u| self.law.command(sample.positions(), sample.velocities(), u));
        true
    }

    /// The coordinates n of the samples it answers.
    pub fn dof(&self) -> usize {
        self.law.dof()
    }

    /// The inputs m of its commands.
    pub fn inputs(&self) -> usize {
        self.law.inputs()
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
    use bus::message::OwnedState;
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

    /// One step on `sample`: the command, if answered.
    fn step(c: &mut Controller, sample: &OwnedState) -> Option<OwnedCommand> {
        let mut command = OwnedCommand::default();
        c.step(&sample.view(), &mut command).then_some(command)
    }

    /// u = -q': with `Difference` the velocity is the backward difference
    /// over the ticks that actually passed.
    #[test]
    fn difference_velocity_spans_lost_ticks() {
        let mut c = controller(Velocity::Difference, None);
        let s = |seq: u64, q: f64| OwnedState::new(seq, seq * 10_000_000, &[q], &[99.0]);
        assert_eq!(step(&mut c, &s(0, 1.0)).expect("cmd").values, [-0.0]);
        assert_eq!(step(&mut c, &s(1, 1.5)).expect("cmd").values, [-50.0]);
        assert_eq!(step(&mut c, &s(3, 2.5)).expect("cmd").values, [-50.0]);
        assert_eq!((c.gaps(), c.lost()), (1, 1));
        assert!(step(&mut c, &s(3, 9.0)).is_none(), "a repeated tick is not answered");
        let two = OwnedState::new(4, 4_000_000, &[1.0, 2.0], &[0.0, 0.0]);
        assert!(step(&mut c, &two).is_none(), "a sample of another size");
        let mut short = s(5, 1.0);
        short.values.pop();
        assert!(step(&mut c, &short).is_none(), "a sample shorter than its header says");
    }

    #[test]
    fn sensor_velocity_and_saturation() {
        let mut c = controller(Velocity::Sensor, Some(2.0));
        let cmd = step(&mut c, &OwnedState::new(0, 0, &[1.0], &[5.0])).expect("cmd");
        assert_eq!((cmd.seq, cmd.inputs, &cmd.values[..]), (0, 1, &[-2.0][..]));
        let mut end = OwnedState::new(1, 1, &[1.0], &[0.0]);
        end.flags = bus::message::FLAG_END_OF_RUN;
        assert!(step(&mut c, &end).is_none(), "the end-of-run sample is not answered");
    }
}
