//! The control path's board (`bus::board`) against the stream it stands
//! beside: the loop's inlet ([`Bus::latest`]) gets the newest message once,
//! skips what it fell behind on where the stream keeps every sample, finds
//! the board of a publisher that replaced a dead one, and reads the stream
//! when the message is longer than any slot; every wake path.

use std::time::Duration;

use bus::board::CLASSES;
use bus::message::OwnedState;
use bus::port::MEASUREMENT;
use bus::{Bus, Domain, Inlet, WakePath};
use stack_tests::stack::unique_domain;

const ALL: [WakePath; 4] = [WakePath::Lane, WakePath::Futex, WakePath::FdPoll, WakePath::TimedWait];

/// What one drain gives: the ticks, and the first value of each.
fn drained(inlet: &Inlet<bus::message::StateHeader>) -> Vec<(u64, f64)> {
    let mut got = Vec::new();
    inlet.drain(|s| got.push((s.seq, s.values[0]))).expect("drain");
    got
}

fn state(seq: u64, dof: usize) -> OwnedState {
    OwnedState::new(seq, seq * 1_000_000, &vec![seq as f64; dof], &vec![0.0; dof])
}

/// Runs `body` in a fresh domain of `wake`, then checks nothing is left.
fn in_domain(what: &str, wake: WakePath, body: impl FnOnce(&Domain)) {
    let domain = Domain::new(&unique_domain(what)).expect("domain").with_wake_path(wake);
    body(&domain);
    let left = bus::cleanup::remove_leftovers(&domain).expect("cleanup");
    assert!(left.is_empty(), "{what}, {wake:?}: {left:?}");
}

#[test]
fn the_latest_inlet_gets_the_newest_message_once_and_the_stream_every_one() {
    for wake in ALL {
        in_domain("board-newest", wake, |domain| {
            let bus = Bus::join(domain, "board-test").expect("bus");
            let latest = bus.latest(MEASUREMENT).expect("latest");
            let stream = bus.inlet(MEASUREMENT, 16).expect("inlet");
            let outlet = bus.outlet(MEASUREMENT, 4).expect("outlet");
            assert!(drained(&latest).is_empty(), "{wake:?}: nothing written yet");
            for k in 1..=3 {
                outlet.publish_owned(&state(k, 2)).expect("publish");
            }
            assert!(latest.wait(Duration::from_secs(5)).expect("wait"), "{wake:?}: woken");
            assert_eq!(drained(&latest), [(3, 3.0)], "{wake:?}: the newest only");
            assert!(drained(&latest).is_empty(), "{wake:?}: once");
            assert_eq!(drained(&stream), [(1, 1.0), (2, 2.0), (3, 3.0)], "{wake:?}: the stream keeps all");
            // The same message written again is news (the plant offers
            // its last sample again after a silent wait).
            outlet.publish_owned(&state(3, 2)).expect("publish");
            assert_eq!(drained(&latest), [(3, 3.0)], "{wake:?}: offered again");
        });
    }
}

#[test]
fn an_inlet_made_after_the_board_reads_what_is_written_from_then_on() {
    in_domain("board-late", WakePath::Futex, |domain| {
        let bus = Bus::join(domain, "board-test").expect("bus");
        let outlet = bus.outlet(MEASUREMENT, 4).expect("outlet");
        outlet.publish_owned(&state(1, 2)).expect("publish");
        let latest = bus.latest(MEASUREMENT).expect("latest");
        assert!(drained(&latest).is_empty(), "what was there before the inlet counts as read");
        outlet.publish_owned(&state(2, 2)).expect("publish");
        assert_eq!(drained(&latest), [(2, 2.0)]);
    });
}

/// A restarted process has a new node and its own board (iceoryx2 keeps
/// a dead writer's entry taken): the inlet, woken without news on the
/// board it reads, finds the new one.
#[test]
fn the_latest_inlet_follows_a_publisher_that_replaced_its_predecessor() {
    for wake in ALL {
        in_domain("board-restart", wake, |domain| {
            let reader = Bus::join(domain, "board-reader").expect("bus");
            let latest = reader.latest(MEASUREMENT).expect("latest");
            {
                let first = Bus::join(domain, "board-first").expect("bus");
                let outlet = first.outlet(MEASUREMENT, 4).expect("outlet");
                outlet.publish_owned(&state(1, 2)).expect("publish");
                assert!(latest.wait(Duration::from_secs(5)).expect("wait"), "{wake:?}");
                assert_eq!(drained(&latest), [(1, 1.0)], "{wake:?}: the first publisher's");
            }
            let second = Bus::join(domain, "board-second").expect("bus");
            let outlet = second.outlet(MEASUREMENT, 4).expect("outlet");
            outlet.publish_owned(&state(2, 2)).expect("publish");
            assert!(latest.wait(Duration::from_secs(5)).expect("wait"), "{wake:?}");
            assert_eq!(drained(&latest), [(2, 2.0)], "{wake:?}: the second publisher's");
            outlet.publish_owned(&state(3, 2)).expect("publish");
            assert!(latest.wait(Duration::from_secs(5)).expect("wait"), "{wake:?}");
            assert_eq!(drained(&latest), [(3, 3.0)], "{wake:?}");
        });
    }
}

#[test]
fn a_message_longer_than_every_slot_goes_by_the_stream() {
    let dof = CLASSES[CLASSES.len() - 1] / 2 + 1;
    in_domain("board-long", WakePath::Futex, |domain| {
        let bus = Bus::join(domain, "board-test").expect("bus");
        let latest = bus.latest(MEASUREMENT).expect("latest");
        let outlet = bus.outlet(MEASUREMENT, 2 * dof).expect("outlet");
        outlet.publish_owned(&state(1, dof)).expect("publish");
        assert!(latest.wait(Duration::from_secs(5)).expect("wait"), "woken");
        assert_eq!(drained(&latest), [(1, 1.0)], "from the stream");
        for k in 2..=3 {
            outlet.publish_owned(&state(k, dof)).expect("publish");
        }
        assert_eq!(drained(&latest), [(3, 3.0)], "the newest there too");
    });
}

#[test]
fn every_slot_size_carries_its_longest_message() {
    for n in CLASSES {
        in_domain("board-sizes", WakePath::Futex, |domain| {
            let bus = Bus::join(domain, "board-test").expect("bus");
            let latest = bus.latest(MEASUREMENT).expect("latest");
            let outlet = bus.outlet(MEASUREMENT, n).expect("outlet");
            outlet.publish_owned(&state(5, n / 2)).expect("publish");
            let mut got = Vec::new();
            latest.drain(|s| got.push((s.seq, s.values.to_vec()))).expect("drain");
            let mut want = vec![5.0; n / 2];
            want.resize(n, 0.0);
            assert_eq!(got, [(5, want)], "slot of {n}");
        });
    }
}

/// The lane's sequence lock under a writer on the other core: every
/// message read is whole (all its values its tick's), and none comes twice.
#[test]
fn a_lane_never_hands_out_a_message_half_written() {
    const MESSAGES: u64 = 20_000;
    const DOF: usize = 32;
    in_domain("lane-torn", WakePath::Lane, |domain| {
        let reader = Bus::join(domain, "lane-reader").expect("bus");
        let latest = reader.latest(MEASUREMENT).expect("latest");
        let writer_domain = domain.clone();
        let writer = std::thread::spawn(move || {
            let bus = Bus::join(&writer_domain, "lane-writer").expect("bus");
            let outlet = bus.outlet(MEASUREMENT, 2 * DOF).expect("outlet");
            for k in 1..=MESSAGES {
                outlet.publish_owned(&state(k, DOF)).expect("publish");
            }
        });
        let (mut read, mut last) = (0, 0);
        while last < MESSAGES {
            latest.wait(Duration::from_millis(50)).expect("wait");
            latest
                .drain(|s| {
                    assert!(s.seq > last, "tick {} after {last}", s.seq);
                    assert!(s.values[..DOF].iter().all(|&v| v == s.seq as f64), "tick {}: {:?}", s.seq, s.values);
                    (read, last) = (read + 1, s.seq);
                })
                .expect("drain");
            if writer.is_finished() && last < MESSAGES {
                latest.drain(|s| last = s.seq).expect("drain");
                break;
            }
        }
        writer.join().expect("writer");
        assert_eq!(last, MESSAGES, "the last message arrives");
        assert!(read > 1, "read {read}");
    });
}
