//! Command validation (issue 7): what the plant makes of a command before it
//! applies it. A command of the wrong size or with a non-finite value is
//! rejected (the tick then counts as missed, and the watchdog sees it); with
//! an input limit U, a value beyond `[-U, U]` is clamped to it. Each outcome
//! is counted in the summary and announced as a plant event.

use bus::message::Command;

/// What the plant does with one command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Apply it as it is.
    Apply,
    /// Apply it with its values clamped to the limit.
    Clamped,
    /// Drop it: wrong size or a non-finite value.
    Reject,
}

/// Checks `command` for a plant of `inputs` inputs with the input limit
/// `limit` (the clamping itself is the caller's, as it copies the values).
pub fn validate(command: &Command<'_>, inputs: usize, limit: Option<f64>) -> Verdict {
    if !command.fits(inputs) {
        return Verdict::Reject;
    }
    match limit {
        Some(limit) if command.input().iter().any(|v| v.abs() > limit) => Verdict::Clamped,
        _ => Verdict::Apply,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::message::{OwnedCommand, OwnedState};

    fn command(u: &[f64]) -> OwnedCommand {
        OwnedCommand::answering(&OwnedState::new(7, 7_000_000, &[0.0, 0.0], &[0.0, 0.0]).view(), u)
    }

    #[test]
    fn finite_commands_within_the_limit_apply_unchanged() {
        let c = command(&[1.5, -2.0]);
        assert_eq!(validate(&c.view(), 2, None), Verdict::Apply);
        assert_eq!(validate(&c.view(), 2, Some(2.0)), Verdict::Apply, "the limit itself is allowed");
    }

    #[test]
    fn values_beyond_the_limit_are_clamped() {
        assert_eq!(validate(&command(&[3.0, -1e9]).view(), 2, Some(2.5)), Verdict::Clamped);
        assert_eq!(validate(&command(&[1.0, -2.6]).view(), 2, Some(2.5)), Verdict::Clamped);
    }

    #[test]
    fn non_finite_or_missized_commands_are_rejected_even_without_a_limit() {
        for u in [[f64::NAN, 0.0], [0.0, f64::INFINITY], [f64::NEG_INFINITY, 1.0]] {
            assert_eq!(validate(&command(&u).view(), 2, None), Verdict::Reject, "{u:?}");
            assert_eq!(validate(&command(&u).view(), 2, Some(1.0)), Verdict::Reject, "{u:?}");
        }
        assert_eq!(validate(&command(&[1.0]).view(), 2, None), Verdict::Reject, "one input for two");
    }
}
