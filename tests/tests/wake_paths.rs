//! The wake paths (`bus::wake`): each one wakes an inlet when its
//! topic is notified and lets it sleep out its timeout when not, carries
//! every tick of the raw chain across three processes, and a domain refuses
//! a process that asks for a different event concept than the one its
//! topics were made with.

use std::process::Command;
use std::time::{Duration, Instant};

use bus::message::OwnedState;
use bus::port::MEASUREMENT;
use bus::{Bus, Domain, WakePath};
use stack_tests::stack::{assert_nothing_left, bin_dir, exclusive, unique_domain};

const ALL: [WakePath; 4] = [WakePath::Lane, WakePath::Futex, WakePath::FdPoll, WakePath::TimedWait];

#[test]
fn an_inlet_sleeps_out_its_timeout_and_wakes_on_a_notification() {
    for wake in ALL {
        let domain = Domain::new(&unique_domain("wake")).expect("domain").with_wake_path(wake);
        {
            let bus = Bus::join(&domain, "wake-test").expect("bus");
            let inlet = bus.inlet(MEASUREMENT, 4).expect("inlet");
            let outlet = bus.outlet(MEASUREMENT, 2).expect("outlet");
            let start = Instant::now();
            assert!(!inlet.wait(Duration::from_millis(30)).expect("wait"), "{wake:?}: nothing was sent");
            let slept = start.elapsed();
            assert!(slept >= Duration::from_millis(29), "{wake:?}: slept only {slept:?} of 30 ms");
            outlet.publish_owned(&OwnedState::new(7, 0, &[1.0], &[0.0])).expect("publish");
            assert!(inlet.wait(Duration::from_secs(5)).expect("wait"), "{wake:?}: the notification woke it");
            let mut seqs = Vec::new();
            assert_eq!(inlet.drain(|s| seqs.push(s.seq)).expect("drain"), 1, "{wake:?}");
            assert_eq!(seqs, [7], "{wake:?}");
            assert!(!inlet.wait(Duration::from_millis(5)).expect("wait"), "{wake:?}: the wake-up was consumed");
        }
        assert!(bus::cleanup::remove_leftovers(&domain).expect("cleanup").is_empty(), "{wake:?}");
    }
}

#[test]
fn a_domain_refuses_a_process_of_another_event_concept() {
    let name = unique_domain("wake-mix");
    let futex = Domain::new(&name).expect("domain").with_wake_path(WakePath::Futex);
    {
        let first = Bus::join(&futex, "first").expect("bus");
        let _inlet = first.inlet(MEASUREMENT, 4).expect("inlet");
        // fd-poll and timed-wait share one concept with each other, not with futex.
        let other = Bus::join(&futex.clone().with_wake_path(WakePath::FdPoll), "second").expect("bus");
        let Err(err) = other.outlet(MEASUREMENT, 2) else { panic!("an outlet of another concept was made") };
        let line = err.to_string();
        assert!(line.contains("runs another wake-up than unix-datagram (--wake-path fd-poll)"), "{line}");
        assert!(line.contains(&format!("domain {name:?}")), "{line}");
    }
    assert!(bus::cleanup::remove_leftovers(&futex).expect("cleanup").is_empty());
}

/// The raw chain in lockstep on `wake`: 1000 ticks, each answered (the
/// source fails on a tick without its command), relays with `relay_flags`;
/// returns the relays' closing lines.
fn raw_chain(wake: WakePath, relay_flags: &[&str]) -> String {
    let domain = unique_domain("wake-raw");
    let bus = ["--domain", domain.as_str(), "--wake-path", wake.name()];
    let relay = |role: &str| {
        Command::new(bin_dir().join("raw-chain"))
            .args(bus)
            .arg(role)
            .args(relay_flags)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("raw-chain relay")
    };
    let relays = [relay("answer"), relay("forward")];
    let source = Command::new(bin_dir().join("raw-chain"))
        .args(bus)
        .args(["source", "--pace", "lockstep", "--rate", "1000", "--duration", "1"])
        .output()
        .expect("raw-chain source");
    let mut lines = String::new();
    for child in relays {
        let out = child.wait_with_output().expect("relay ends after the end of the run");
        assert!(out.status.success(), "{wake:?}: {}", String::from_utf8_lossy(&out.stderr));
        lines += &String::from_utf8_lossy(&out.stderr);
    }
    let err = String::from_utf8_lossy(&source.stderr);
    assert!(source.status.success(), "{wake:?}: {err}");
    assert!(err.contains("raw-lockstep: 1000 ticks"), "{wake:?}: {err}");
    let _ = Command::new(bin_dir().join("pdp-domain")).args(["clean", "--domain", &domain]).output();
    assert_nothing_left(&domain);
    lines
}

#[test]
fn every_wake_path_carries_every_tick_of_the_raw_chain() {
    let _one = exclusive();
    for wake in ALL {
        let lines = raw_chain(wake, &[]);
        assert!(lines.contains("end of run: 1001 samples in, 1001 out"), "{wake:?}: {lines}");
    }
    // The probe's loop (--phases) carries them too and times each phase.
    let lines = raw_chain(WakePath::Futex, &["--phases"]);
    for who in ["raw-forward", "raw-answer"] {
        let line = lines.lines().find(|l| l.starts_with(who)).unwrap_or_else(|| panic!("{who}: {lines}"));
        // A hop is timed when its sample is the first of a wake-up; on a
        // loaded machine some wake-ups find two (980 of 1001 timed here, 862
        // on CI): the test asks for most hops (over half), never more than
        // the samples. How quiet the machine is belongs to the benchmark.
        let hops: u64 = line.split("us, ").nth(1).and_then(|r| r.split(' ').next()?.parse().ok()).expect(line);
        assert!((501..=1001).contains(&hops) && line.contains("hops): awake "), "{line}");
        assert!(line.contains("; receive ") && line.contains("; send ") && line.contains("; notify "), "{line}");
    }
}
