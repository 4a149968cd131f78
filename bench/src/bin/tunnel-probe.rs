//! `tunnel-probe`: the round trip of an 80-byte sample (the pendulum's
//! state sample) over iceoryx2's zenoh tunnel (`iox2 link tunnel zenoh`),
//! the transport `pdp-bridge` was measured against (docs/hosts.md). `pong`
//! on one host answers every sample of `probe/ping` on `probe/pong`; `ping`
//! on the other sends one each period and waits (bounded) for its answer.
//! Both use iceoryx2's `ipc` service with default settings, the only
//! service type and settings the tunnel carries; each sample is followed by
//! a notification on the event service of the same name, which is what
//! wakes the tunnel (`--listener`) and the receiver. `scripts/bench-tunnel.sh`
//! runs it.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use wire::cli::{Failure, finish};

/// Ten words: 80 bytes, the first the round's number.
type Payload = [u64; 10];

/// A round trip over the tunnel.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    #[command(subcommand)]
    role: Role,
}

#[derive(Debug, Subcommand)]
enum Role {
    /// Answer every ping, for this many seconds.
    Pong {
        /// Seconds to answer for.
        #[arg(long, default_value_t = 60)]
        seconds: u64,
    },
    /// Send pings and time their answers.
    Ping {
        /// Round trips.
        #[arg(long, default_value_t = 1000)]
        rounds: u64,
        /// One round every this many microseconds.
        #[arg(long, default_value_t = 1000)]
        period_us: u64,
        /// Seconds to wait for the tunnels to discover each other first.
        #[arg(long, default_value_t = 3)]
        discovery_s: u64,
    },
}

/// One direction's ports.
struct Ends {
    publisher: Publisher<ipc::Service, Payload, ()>,
    notifier: Notifier<ipc::Service>,
    subscriber: Subscriber<ipc::Service, Payload, ()>,
    listener: Listener<ipc::Service>,
}

fn fail(what: &str) -> impl Fn(&dyn std::fmt::Debug) -> Failure + '_ {
    move |e| Failure::failed(format!("{what}: {e:?}"))
}

/// Publishes on `out`, subscribes to `into`.
fn ends(out: &str, into: &str) -> Result<Ends, Failure> {
    let node = NodeBuilder::new().create::<ipc::Service>().map_err(|e| fail("node")(&e))?;
    let name = |n: &str| ServiceName::new(n).map_err(|e| fail("service name")(&e));
    let data = |n: &str| {
        node.service_builder(&name(n)?).publish_subscribe::<Payload>().open_or_create().map_err(|e| fail(n)(&e))
    };
    let event = |n: &str| node.service_builder(&name(n)?).event().open_or_create().map_err(|e| fail(n)(&e));
    Ok(Ends {
        publisher: data(out)?.publisher_builder().create().map_err(|e| fail("publisher")(&e))?,
        notifier: event(out)?.notifier_builder().create().map_err(|e| fail("notifier")(&e))?,
        subscriber: data(into)?.subscriber_builder().create().map_err(|e| fail("subscriber")(&e))?,
        listener: event(into)?.listener_builder().create().map_err(|e| fail("listener")(&e))?,
    })
}

impl Ends {
    fn send(&self, p: Payload) -> Result<(), Failure> {
        self.publisher.send_copy(p).map_err(|e| fail("send")(&e))?;
        self.notifier.notify().map(|_| ()).map_err(|e| fail("notify")(&e))
    }

    /// Waits up to `wait` for a notification, then takes what has come:
    /// (the rounds received, whether none had come).
    fn take(&self, wait: Duration, mut each: impl FnMut(Payload)) -> Result<bool, Failure> {
        self.listener.timed_wait(|_| {}, wait).map_err(|e| fail("wait")(&e))?;
        let mut none = true;
        while let Some(s) = self.subscriber.receive().map_err(|e| fail("receive")(&e))? {
            none = false;
            each(*s);
        }
        Ok(none)
    }
}

fn main() -> ExitCode {
    match wire::cli::parse::<Args>("tunnel-probe") {
        Ok(args) => finish("tunnel-probe", run(&args)),
        Err(code) => code,
    }
}

fn run(args: &Args) -> Result<(), Failure> {
    match args.role {
        Role::Pong { seconds } => {
            let e = ends("probe/pong", "probe/ping")?;
            let end = Instant::now() + Duration::from_secs(seconds);
            let mut answers = Vec::new();
            while Instant::now() < end {
                e.take(Duration::from_millis(100), |p| answers.push(p))?;
                for p in answers.drain(..) {
                    e.send(p)?;
                }
            }
            Ok(())
        }
        Role::Ping { rounds, period_us, discovery_s } => {
            let e = ends("probe/ping", "probe/pong")?;
            std::thread::sleep(Duration::from_secs(discovery_s));
            let (mut rtts, mut lost, mut empty_wakes) = (Vec::new(), 0, 0);
            for round in 1..=rounds {
                let t = Instant::now();
                e.send([round; 10])?;
                let mut got = false;
                // A wake-up may come before its sample: wait in 1 ms slices.
                while !got && t.elapsed() < Duration::from_secs(1) {
                    empty_wakes += u64::from(e.take(Duration::from_millis(1), |p| got |= p[0] == round)?);
                }
                if got {
                    rtts.push(t.elapsed().as_secs_f64() * 1e6);
                } else {
                    lost += 1;
                }
                std::thread::sleep(Duration::from_micros(period_us).saturating_sub(t.elapsed()));
            }
            if rtts.is_empty() {
                return Err(Failure::failed(format!("{lost} of {rounds} rounds lost: nothing came back")));
            }
            rtts.sort_by(f64::total_cmp);
            let q = |p: f64| rtts[((rtts.len() - 1) as f64 * p).round() as usize];
            println!(
                "tunnel-probe: {} of {rounds} round trips, {lost} lost: p50 {:.1} us, p99 {:.1} us, max {:.1} us; {empty_wakes} 1-ms waits ended without the sample",
                rtts.len(),
                q(0.5),
                q(0.99),
                q(1.0)
            );
            Ok(())
        }
    }
}
