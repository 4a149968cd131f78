use bus::message::{OwnedCommand, OwnedState};

use super::*;
use crate::timing::TraceHeader;

const T: u64 = 1_000_000;

fn config(watchdog: u64) -> PolicyConfig {
    PolicyConfig {
        period_ns: T,
        inputs: 1,
        watchdog,
        safe: SafeState::Zero,
        after_trip: AfterTrip::Resume,
        input_limit: Some(5.0),
    }
}

fn command(seq: u64, u: f64) -> OwnedCommand {
    OwnedCommand::answering(&OwnedState::new(seq, seq * T, &[0.0], &[0.0]).view(), &[u])
}

struct Harness {
    policy: TickPolicy,
    stats: RunStats,
    notices: Vec<Notice>,
}

impl Harness {
    fn new(watchdog: u64) -> Self {
        let trace = TimingTrace::with_capacity(TraceHeader { rate_hz: 1000, mode: "test".into() }, 100);
        Self {
            policy: TickPolicy::new(config(watchdog), Some(trace)),
            stats: RunStats::new(1, 1, 0),
            notices: Vec::new(),
        }
    }

    fn admit(&mut self, k: u64, seq: u64, u: f64, at_ns: u64) {
        let notices = &mut self.notices;
        self.policy.admit(&mut self.stats, k, &command(seq, u).view(), at_ns, 1, &mut |n| notices.push(n));
    }

    fn close(&mut self, k: u64) -> Vec<(u64, f64)> {
        let notices = &mut self.notices;
        self.policy
            .close(&mut self.stats, k, 0, &mut |n| notices.push(n))
            .iter()
            .map(|(offset_ns, u)| (offset_ns, u[0]))
            .collect()
    }
}

/// On time: the command acts from its arrival in its own tick. Late: it
/// acts from the start of the next tick (before that tick's own command),
/// and its tick is a miss.
#[test]
fn commands_act_from_their_arrival_and_late_ones_from_the_next_tick() {
    let mut h = Harness::new(0);
    h.admit(0, 0, 1.0, 70_000);
    assert_eq!(h.close(0), [(70_000, 1.0)]);
    h.admit(1, 1, 2.0, 2 * T + 10_000); // arrived after tick 1 ended
    assert_eq!(h.close(1), []);
    h.admit(2, 2, 3.0, 2 * T + 60_000);
    assert_eq!(h.close(2), [(10_000, 2.0), (60_000, 3.0)]);
    assert_eq!(h.notices, [Notice::Missed(1)]);
    let o = h.stats.outcome(&["x".into()], &[0.0], [0.0, 1.0]);
    assert_eq!((o.deadline_misses, o.late_commands), (1, 1));
    let trace = h.policy.trace().expect("kept");
    assert_eq!(trace.state_counts(), [2, 1, 0]);
    assert_eq!(trace.arrivals()[1], crate::timing::Arrival { tick: 1, seq: 1, at_ns: 2 * T + 10_000 });
}

/// Rejected commands are misses; W misses in a row trip the watchdog to
/// zero input, an on-time command resumes; clamps are announced once per
/// run of clamped ticks.
#[test]
fn rejections_trip_the_watchdog_and_clamps_are_announced_once_per_run() {
    let mut h = Harness::new(2);
    h.admit(0, 0, f64::NAN, 0);
    assert_eq!(h.close(0), []);
    h.admit(1, 1, f64::NAN, T);
    assert_eq!(h.close(1), [(0, 0.0)], "safe: zero input from the trip");
    h.admit(2, 2, 9.0, 2 * T);
    h.admit(2, 2, 9.0, 2 * T + 5); // a second clamped one of the same tick
    assert_eq!(h.close(2), [(0, 5.0), (5, 5.0)]);
    let kinds: Vec<Notice> = h.notices.clone();
    assert_eq!(
        kinds,
        [
            Notice::Rejected { seq: 0, count: 1, inputs: 1, whole: true },
            Notice::Missed(0),
            Notice::Rejected { seq: 1, count: 2, inputs: 1, whole: true },
            Notice::Missed(1),
            Notice::Tripped(1),
            Notice::Clamped { seq: 2, count: 1 },
            Notice::Resumed(2),
        ]
    );
    let o = h.stats.outcome(&["x".into()], &[0.0], [0.0, 1.0]);
    assert_eq!((o.rejected_commands, o.watchdog_trips, o.safe_ticks, o.clamped_commands), (2, 1, 1, 2));
    assert_eq!(h.policy.trace().expect("kept").state_counts(), [1, 1, 1]);
}

/// A command whose values are not as many as its header claims (a foreign
/// publisher's, or one lockstep kept without its values) is rejected, and
/// the notice says it was not whole.
#[test]
fn a_command_without_its_values_is_rejected_as_not_whole() {
    let mut h = Harness::new(0);
    let mut c = command(0, 1.0);
    c.values.clear();
    let notices = &mut h.notices;
    h.policy.admit(&mut h.stats, 0, &c.view(), 10, 1, &mut |n| notices.push(n));
    assert_eq!(h.close(0), []);
    assert_eq!(h.notices[0], Notice::Rejected { seq: 0, count: 1, inputs: 1, whole: false });
}
