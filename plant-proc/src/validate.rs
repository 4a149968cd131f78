//! Command validation (issue 7): what the plant makes of a command before it
//! applies it. A command of the wrong size or with a non-finite value is
//! rejected (the tick then counts as missed, and the watchdog sees it); with
//! an input limit U, a value beyond `[-U, U]` is clamped to it. Each outcome
//! is counted in the summary and announced as a plant event.

use bus::message::Command;

/// What the plant does with one command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Apply it as it is.
    Apply(Command),
    /// Apply it with its values clamped to the limit.
    Clamped(Command),
    /// Drop it: wrong size or a non-finite value.
    Reject,
}

/// Checks `command` for a plant of `inputs` inputs, clamping to `limit`.
pub fn validate(command: &Command, inputs: usize, limit: Option<f64>) -> Verdict {
    if !command.fits(inputs) {
        return Verdict::Reject;
    }
    let Some(limit) = limit else { return Verdict::Apply(*command) };
    if command.input().iter().all(|v| v.abs() <= limit) {
        return Verdict::Apply(*command);
    }
    let mut clamped = *command;
    for v in &mut clamped.u[..inputs] {
        *v = v.clamp(-limit, limit);
    }
    Verdict::Clamped(clamped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::message::StateSample;

    fn command(u: &[f64]) -> Command {
        Command::answering(&StateSample::new(7, 7_000_000, &[0.0, 0.0], &[0.0, 0.0]), u)
    }

    #[test]
    fn finite_commands_within_the_limit_apply_unchanged() {
        let c = command(&[1.5, -2.0]);
        assert_eq!(validate(&c, 2, None), Verdict::Apply(c));
        assert_eq!(validate(&c, 2, Some(2.0)), Verdict::Apply(c), "the limit itself is allowed");
    }

    #[test]
    fn values_beyond_the_limit_are_clamped_to_it() {
        let Verdict::Clamped(c) = validate(&command(&[3.0, -1e9]), 2, Some(2.5)) else { panic!("clamped") };
        assert_eq!((c.seq, c.input()), (7, &[2.5, -2.5][..]));
    }

    #[test]
    fn non_finite_or_missized_commands_are_rejected_even_without_a_limit() {
        for u in [[f64::NAN, 0.0], [0.0, f64::INFINITY], [f64::NEG_INFINITY, 1.0]] {
            assert_eq!(validate(&command(&u), 2, None), Verdict::Reject, "{u:?}");
            assert_eq!(validate(&command(&u), 2, Some(1.0)), Verdict::Reject, "{u:?}");
        }
        assert_eq!(validate(&command(&[1.0]), 2, None), Verdict::Reject, "one input for two");
    }
}
