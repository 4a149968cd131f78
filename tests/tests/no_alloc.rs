//! After start-up, the per-tick path of the stack allocates nothing: the
//! plant model and RK4, plant-proc's tick (the tick policy, zero-order
//! hold, statistics, the timing trace),
//! noise-proc's noise, controller-proc's step (PDP delay line, LQR with
//! differenced velocities), and the bus itself (publish, notify, wait,
//! drain). A counting global allocator checks it, per thread.

use models::{LinearModel, Plant, Rk4};
use nalgebra::DMatrix;
use stack_tests::counting::{Counting, allocations_in};
use stack_tests::reference::root;

use bus::message::{OwnedCommand, OwnedState, StateHeader};
use bus::port::MEASUREMENT;
use bus::relay::Hop;
use bus::{Bus, Domain, WakePath};
use controller_proc::{Controller, Velocity};
use noise_proc::{Injecting, NoiseInjector};
use plant_proc::policy::PolicyConfig;
use plant_proc::run::{Keep, Run};
use plant_proc::sim::PlantSim;
use plant_proc::timing::TraceHeader;
use plant_proc::watchdog::{AfterTrip, SafeState};
use wire::law::{ControlLaw, DelayRounding};
use wire::{ControllerFile, PlantFile};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn plant(name: &str) -> Plant {
    Plant::from_file(&PlantFile::load(&root().join(format!("plants/{name}.toml"))).expect("plant file"))
}

#[test]
fn the_models_and_rk4_do_not_allocate() {
    let n = 20;
    let linear = Plant::Linear(
        LinearModel::new(
            DMatrix::identity(n, n) * 2.0,
            Some(DMatrix::identity(n, n) * 0.1),
            DMatrix::from_fn(n, n, |i, j| if i == j { 3.0 } else { 0.1 }),
            DMatrix::from_element(n, 2, 1.0),
        )
        .expect("valid"),
    );
    for plant in [plant("manipulator"), plant("dip-cart"), linear] {
        let n = plant.dof();
        let mut rk4 = Rk4::new(n);
        let (mut q, mut qd, mut qdd) = (vec![0.1; n], vec![0.0; n], vec![0.0; n]);
        let u = vec![0.2; plant.inputs()];
        let count = allocations_in(|| {
            for _ in 0..100 {
                plant.acceleration(&q, &qd, &u, &mut qdd);
                rk4.step(&plant, &mut q, &mut qd, &u, 1e-3);
            }
        });
        assert_eq!(count, 0, "{n} DOF: {count} allocations in 100 steps");
    }
}

/// One tick of every process, as the reference loop runs them, plus the
/// figures the wall loop records.
#[test]
fn the_per_tick_steps_do_not_allocate() {
    for (name, controller, velocity) in [
        ("dip-cart", "dip-cart-pdp-paper", Velocity::Sensor),
        ("dip-cart", "dip-cart-lqr", Velocity::Difference),
        ("shear-building-20", "shear-building-20-pdp", Velocity::Sensor),
        ("chain-100", "chain-100-lqr", Velocity::Sensor),
    ] {
        let file = ControllerFile::load(&root().join(format!("controllers/{controller}.toml"))).expect("controller");
        let law = ControlLaw::new(&file, 1000.0, DelayRounding::Refuse).expect("law");
        let mut ctl = Controller::new(velocity.apply(law).expect("LQR").saturating(Some(100.0)));
        let mut noise = Injecting::new(NoiseInjector::new(1e-9, 1e-9, 1_000_000, 7));
        let plant = plant(name);
        let (n, m) = (plant.dof(), plant.inputs());
        let sim = PlantSim::new(plant, &vec![0.05; n], 1000, 2);
        // The tick policy with its watchdog and clamp, and the timing trace.
        let policy = PolicyConfig {
            period_ns: 1_000_000,
            inputs: m,
            watchdog: 20,
            safe: SafeState::Zero,
            after_trip: AfterTrip::Resume,
            input_limit: Some(50.0),
        };
        let timing = Some((TraceHeader { rate_hz: 1000, mode: "wall".into() }, 1200));
        let keep = Keep { trace_ticks: None, timing };
        let mut run = Run::new(sim, (0..n).map(|i| format!("q{i}")).collect(), [0.5, 1.0], policy, keep);
        let (mut measurement, mut sensor, mut command) =
            (OwnedState::default(), OwnedState::default(), OwnedCommand::default());
        let mut tick = |run: &mut Run| {
            run.measure(&mut measurement);
            assert!(noise.step(&measurement.view(), &mut sensor), "a sensor sample");
            noise.ahead(); // the next sample's noise, as noise-proc draws it
            assert!(ctl.step(&sensor.view(), &mut command), "a command");
            let k = command.seq;
            run.stats_mut().woke(20_000);
            // Commands arriving mid-tick and late, as in wall mode; every
            // fifth tick a miss.
            let at = k * 1_000_000 + if k.is_multiple_of(5) { 1_200_000 } else { 400_000 };
            run.admit(&command.view(), at, 50_000, &mut |_| {});
            run.close(20_000, &mut |_| {});
        };
        for _ in 0..200 {
            tick(&mut run); // start-up: the delay line fills
        }
        let count = allocations_in(|| {
            for _ in 0..1000 {
                tick(&mut run);
            }
        });
        assert_eq!(count, 0, "{controller}: {count} allocations in 1000 ticks");
    }
}

/// Publish, notify, wait and drain on a real iceoryx2 topic, in a domain of
/// this test's own, on every wake path, with samples of the cart's size and
/// of a 200-DOF chain, through the stream and through the board or lane (the
/// loop's inlet, [`Bus::latest`], made before the outlet, so it opens the
/// board or lane on its first drain). Waiting and draining allocate nothing; the
/// board's write neither.
/// Publishing makes exactly one allocation per sample, inside iceoryx2
/// 0.10: every loan wraps the chunk's shared state in a new `Arc`
/// (`port/details/chunk_mut_shared_state.rs`, `ChunkMutSharedState::new`),
/// and `send_copy` loans too; the outlet loans the next sample as it
/// publishes one (`Outlet::ready`). A message shorter than its outlet's
/// length (made for 6, sent with 4) gives that sample back and loans one
/// of its own length: two. The test pins those counts, so a change either
/// way is seen.
#[test]
fn the_bus_allocates_only_iceoryx2s_one_per_published_sample() {
    for wake in [WakePath::Lane, WakePath::Futex, WakePath::FdPoll, WakePath::TimedWait] {
        for (made_for, dof) in [(4, 2), (6, 2), (400, 200)] {
            let name = format!("t{}-noalloc-{}-{dof}", std::process::id(), wake.name());
            let domain = Domain::new(&name).expect("domain").with_wake_path(wake);
            let (seen, publish, receive) = {
                let bus = Bus::join(&domain, "noalloc").expect("bus");
                let inlet = bus.inlet(MEASUREMENT, 16).expect("inlet");
                let latest = bus.latest(MEASUREMENT).expect("latest");
                let outlet = bus.outlet(MEASUREMENT, made_for).expect("outlet");
                let (q, qd) = (vec![0.1; dof], vec![0.0; dof]);
                let mut seen = [0u64; 2];
                let (mut publish, mut receive) = (0, 0);
                for k in 0..1100u64 {
                    let header = StateHeader::new(k, k * 1_000_000, dof);
                    let p = allocations_in(|| {
                        outlet.publish(&header, &[&q, &qd]).expect("publish");
                    });
                    let r = allocations_in(|| {
                        for (inlet, seen) in [&inlet, &latest].into_iter().zip(&mut seen) {
                            assert!(inlet.wait(std::time::Duration::from_millis(100)).expect("wait"), "woken");
                            inlet
                                .drain(|s| {
                                    assert!(s.is_of(dof) && s.positions()[dof - 1] == 0.1);
                                    *seen += s.seq;
                                })
                                .expect("drain");
                        }
                    });
                    if k >= 100 {
                        publish += p;
                        receive += r; // after start-up
                    }
                }
                (seen, publish, receive)
            };
            // Clean up first, so that a failing assertion leaves nothing behind.
            let left = bus::cleanup::remove_leftovers(&domain).expect("cleanup");
            let case = format!("{wake:?}, {dof} coordinates, outlet for {made_for}");
            assert!(left.is_empty(), "{case}: {left:?}");
            let all = (0..1100).sum::<u64>();
            assert_eq!(seen, [all; 2], "{case}: every sample arrived, on the stream and on the board");
            assert_eq!(receive, 0, "{case}: waiting and draining allocated {receive} times in 1000 rounds");
            let loans = if made_for == 2 * dof { 1000 } else { 2000 };
            assert_eq!(publish, loans, "{case}, outlet for {made_for}: {publish} allocations for 1000 samples");
        }
    }
}

/// A control topic's stream that only the loop's inlets subscribe to gets
/// no samples (they read the board): publishing then allocates nothing at
/// all. A stream inlet joining brings the samples back, one loan each.
#[test]
fn a_stream_only_the_loop_subscribes_to_is_not_sent() {
    let domain = Domain::new(&format!("t{}-noalloc-board", std::process::id())).expect("domain");
    let (alone, joined, streamed) = {
        let bus = Bus::join(&domain, "noalloc").expect("bus");
        let latest = bus.latest(MEASUREMENT).expect("latest");
        let outlet = bus.outlet(MEASUREMENT, 4).expect("outlet");
        let (q, qd) = ([0.1; 2], [0.0; 2]);
        let rounds = |from: u64| {
            let mut publish = 0;
            for k in from..from + 1100 {
                let p = allocations_in(|| outlet.publish(&StateHeader::new(k, k, 2), &[&q, &qd]).expect("publish"));
                assert_eq!(latest.drain(|s| assert_eq!(s.seq, k)).expect("drain"), 1, "tick {k}");
                if k >= from + 100 {
                    publish += p;
                }
            }
            publish
        };
        let alone = rounds(0);
        let stream = bus.inlet(MEASUREMENT, 16).expect("inlet");
        let joined = rounds(2000);
        let mut streamed = 0;
        stream.drain(|_| streamed += 1).expect("drain");
        (alone, joined, streamed)
    };
    let left = bus::cleanup::remove_leftovers(&domain).expect("cleanup");
    assert!(left.is_empty(), "{left:?}");
    assert_eq!(alone, 0, "{alone} allocations for 1000 samples on the board alone");
    assert_eq!(joined, 1000, "{joined} allocations for 1000 samples with a stream inlet");
    assert_eq!(streamed, 16, "the stream inlet kept its newest 16");
}
