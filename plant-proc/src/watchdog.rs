//! The plant's watchdog (issue 7): after `limit` consecutive ticks without
//! an on-time command the plant enters its safe state (zero input, or the
//! last input held), as libfranka stops a robot after 20 missed 1 kHz
//! packets. When on-time commands return it resumes, or stays safe until
//! the end of the run. A pure state machine: the wall loop feeds it one
//! verdict per tick and applies the state; the run statistics count the
//! trips and the ticks spent safe.

/// What the plant applies while safe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafeState {
    /// Zero input.
    Zero,
    /// The last input, held.
    Hold,
}

impl SafeState {
    /// For messages: "zero input" or "last input held".
    pub fn describe(self) -> &'static str {
        match self {
            Self::Zero => "zero input",
            Self::Hold => "last input held",
        }
    }
}

/// What a trip leads to once on-time commands return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AfterTrip {
    /// Apply the commands again.
    Resume,
    /// Stay in the safe state until the end of the run.
    Stay,
}

/// A change of state at one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// None.
    Steady,
    /// The limit was reached: safe from this tick on.
    Tripped,
    /// An on-time command after a trip: commands apply again from this tick.
    Resumed,
}

/// The watchdog's state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Watchdog {
    limit: u64,
    after: AfterTrip,
    missed_in_row: u64,
    safe: bool,
}

impl Watchdog {
    /// Trips after `limit` consecutive missed ticks (0: never).
    pub fn new(limit: u64, after: AfterTrip) -> Self {
        Self { limit, after, missed_in_row: 0, safe: false }
    }

    /// One tick, whose command came on time or not.
    pub fn observe(&mut self, on_time: bool) -> Transition {
        if on_time {
            self.missed_in_row = 0;
            if self.safe && self.after == AfterTrip::Resume {
                self.safe = false;
                return Transition::Resumed;
            }
            return Transition::Steady;
        }
        self.missed_in_row += 1;
        if !self.safe && self.limit > 0 && self.missed_in_row >= self.limit {
            self.safe = true;
            return Transition::Tripped;
        }
        Transition::Steady
    }

    /// Whether this tick runs in the safe state.
    pub fn is_safe(&self) -> bool {
        self.safe
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feed(w: &mut Watchdog, ticks: &str) -> Vec<(Transition, bool)> {
        ticks.chars().map(|c| (w.observe(c == '+'), w.is_safe())).collect()
    }

    #[test]
    fn trips_at_the_limit_th_consecutive_miss_and_resumes_on_the_next_on_time_command() {
        let mut w = Watchdog::new(3, AfterTrip::Resume);
        // Two misses, a command (the count restarts), three misses: trip.
        let seen = feed(&mut w, "--+---");
        assert_eq!(seen.iter().filter(|s| s.0 == Transition::Tripped).count(), 1);
        assert_eq!(seen[5], (Transition::Tripped, true));
        assert!(seen[..5].iter().all(|s| !s.1), "safe only from the trip");
        assert_eq!(
            feed(&mut w, "--+"),
            [(Transition::Steady, true), (Transition::Steady, true), (Transition::Resumed, false)]
        );
    }

    #[test]
    fn stays_safe_when_told_and_never_trips_when_off() {
        let mut stay = Watchdog::new(2, AfterTrip::Stay);
        let seen = feed(&mut stay, "--++++");
        assert_eq!(seen[1].0, Transition::Tripped);
        assert!(seen[1..].iter().all(|s| s.1 && s.0 != Transition::Resumed));
        let mut off = Watchdog::new(0, AfterTrip::Resume);
        assert!(feed(&mut off, &"-".repeat(1000)).iter().all(|s| *s == (Transition::Steady, false)));
    }
}
