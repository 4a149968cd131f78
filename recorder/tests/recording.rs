//! The recorder in a real process set: a lockstep run saved to an .rrd file
//! and read back with Rerun's decoder, and a recorder killed mid-run.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{Scalars, TextLog, TimelineName};
use stack_tests::reference::{self, Scenario};
use stack_tests::stack::{launch, processes_in};

fn dip(duration: f64) -> Scenario {
    Scenario { noise_power: 1e-9, seed: 3, ..Scenario::pendulum_pdp(duration) }
}

/// Everything an .rrd file holds, by entity.
struct Decoded {
    recordings: BTreeSet<String>,
    chunks: Vec<Chunk>,
}

fn decode(path: &Path) -> Decoded {
    let file = std::fs::File::open(path).expect("rrd file");
    let mut recordings = BTreeSet::new();
    let mut chunks = Vec::new();
    for msg in DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("an rrd file") {
        match msg.expect("a message") {
            LogMsg::SetStoreInfo(info) if info.info.store_id.is_recording() => {
                recordings.insert(info.info.store_id.recording_id().to_string());
            }
            LogMsg::ArrowMsg(store, arrow) if store.is_recording() => {
                recordings.insert(store.recording_id().to_string());
                chunks.push(Chunk::from_arrow_msg(&arrow).expect("a chunk"));
            }
            _ => {}
        }
    }
    Decoded { recordings, chunks }
}

impl Decoded {
    fn of(&self, entity: &str) -> impl Iterator<Item = &Chunk> {
        let path = rerun::EntityPath::from(entity);
        self.chunks.iter().filter(move |c| c.entity_path() == &path)
    }

    /// (tick, values) of every row of a scalar entity.
    fn scalars(&self, entity: &str) -> Vec<(i64, Vec<f64>)> {
        let component = Scalars::descriptor_scalars().component;
        let mut rows = Vec::new();
        for chunk in self.of(entity) {
            let ticks = chunk.iter_component_indices(TimelineName::from("tick"), component);
            for ((tick, _), values) in ticks.zip(chunk.iter_slices::<f64>(component)) {
                rows.push((tick.as_i64(), values.to_vec()));
            }
        }
        rows.sort_by_key(|r| r.0);
        rows
    }

    fn texts(&self, entity: &str) -> Vec<String> {
        let component = TextLog::descriptor_text().component;
        self.of(entity)
            .flat_map(|c| c.iter_slices::<String>(component).flatten().map(|s| s.to_string()).collect::<Vec<_>>())
            .collect()
    }
}

#[test]
fn a_lockstep_recording_holds_every_tick_of_the_reference_loop() {
    check_recording("save");
}

/// `--record stream:FILE`: the same data, without the footer (flat memory
/// on long runs).
#[test]
fn a_streamed_recording_without_footer_holds_the_same() {
    check_recording("stream");
}

/// The plant's last event is published just before the plant ends, and the
/// recorder reads it a drain later: it must still be there (a segment
/// mapped at the first read, as iceoryx2's growing ones are, was gone by
/// then in about one run of six, and the recorder failed with "gone without
/// announcing the end of the run"). In lockstep the end-of-run event is the
/// run's only one, so short runs, several, show it.
#[test]
fn the_recorder_gets_the_end_of_run_event_after_the_plant_has_gone() {
    for i in 0..8 {
        let run = launch(&dip(0.2), "lockstep", &["output.record=save:{dir}/run.rrd", "output.window_start_s=0.1"]);
        let done = run.finish(false);
        let err = done.stderr();
        assert!(done.output.status.success(), "run {i}: {err}");
        assert!(err.contains("200 commands (0 missing), 1 events"), "run {i}: {err}");
    }
}

/// A recorder whose first drain comes after the whole run (a lockstep run
/// of 200 ticks takes about 70 ms; the recorder is told to drain once a
/// second) still has every sample: a subscriber keeps what a publisher sent
/// only once it is connected to that publisher (its segment mapped), which
/// the recorder is before the plant's first tick. Connected at its first
/// drain instead, it lost every command and sensor sample of a run it fell
/// asleep in (CI, 2026-12-18: "0 sensor samples, 0 commands").
#[test]
fn a_recorder_that_drains_after_the_run_ended_has_every_sample() {
    let run = launch(
        &dip(0.2),
        "lockstep",
        &["output.record=save:{dir}/run.rrd", "output.window_start_s=0.1", "output.record_drain_ms=1000"],
    );
    let done = run.finish(false);
    let err = done.stderr();
    assert!(done.output.status.success(), "{err}");
    let want = "201 measurements (0 missing), 201 sensor samples (0 missing), 200 commands (0 missing), 1 events";
    assert!(err.contains(want), "{err}");
}

/// A recorder started in a domain with no stack says whom it waited for.
#[test]
fn a_recorder_without_a_stack_names_the_process_it_waited_for() {
    let domain = stack_tests::stack::unique_domain("lonely-recorder");
    let out = Command::new(stack_tests::stack::bin_dir().join("recorder"))
        .arg("--plant")
        .arg(reference::root().join("plants/dip-cart.toml"))
        .args(["--save", "/dev/null", "--startup-timeout", "0.2", "--domain", &domain])
        .output()
        .expect("recorder");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let want = format!("pdp/plant/events: no publisher after 0.2 s (is plant-proc running in domain {domain:?}?)");
    assert!(stderr.contains(&want), "{stderr}");
    let domain = bus::Domain::new(&domain).expect("domain");
    assert_eq!(bus::cleanup::remove_leftovers(&domain).expect("cleanup"), Vec::<std::path::PathBuf>::new());
}

/// A lockstep run recorded through `output.record = "SINK:FILE"`, decoded.
fn check_recording(sink: &str) {
    let s = dip(3.0);
    let run = launch(&s, "lockstep", &[&format!("output.record={sink}:{{dir}}/run.rrd")]);
    let rrd = run.dir.join("run.rrd");
    let keep = run.dir.clone();
    let done = run.finish(true);
    assert!(done.output.status.success(), "{}", done.stderr());
    let decoded = decode(&rrd);

    assert_eq!(decoded.recordings.len(), 1, "one recording id for all data: {:?}", decoded.recordings);
    assert_eq!(decoded.recordings.iter().next(), Some(&done.domain));

    // Every tick of the true positions, equal to the in-process loop's.
    let (trace, _) = reference::run(&s);
    let expected: Vec<Vec<f64>> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).take(2).map(|v| v.parse().expect("float")).collect())
        .collect();
    let recorded = decoded.scalars("plant/position");
    let ticks = expected.len();
    let said = done.stderr();
    assert_eq!(recorded.len(), ticks + 1, "ticks 0..=N (the last is the final state)\n{said}");
    for (k, (tick, values)) in recorded.iter().take(ticks).enumerate() {
        assert_eq!((*tick, values), (k as i64, &expected[k]), "tick {k}");
    }
    // The sensor, the noise, the commands and the latencies are there too.
    assert_eq!(decoded.scalars("sensor/position").len(), ticks + 1, "sensor rows\n{said}");
    assert_eq!(decoded.scalars("sensor/noise").len(), ticks + 1, "noise rows\n{said}");
    assert_eq!(decoded.scalars("controller/command").len(), ticks, "command rows\n{said}");
    assert!(decoded.scalars("timing/latency_us").iter().all(|(_, v)| v.len() == 3 && v[2] > 0.0));

    // The mechanism, drawn every 17 ticks at 1 kHz (60 Hz), and the events.
    let frames: usize = decoded.of("mechanism/links").map(Chunk::num_rows).sum();
    assert_eq!(frames, ticks.div_ceil(17) + 1, "mechanism frames");
    assert!(decoded.of("mechanism/cart").count() > 0);
    let events = decoded.texts("events");
    assert!(events.iter().any(|e| e.starts_with("run start")), "{events:?}");
    assert!(events.iter().any(|e| e == "run end after 3000 ticks"), "{events:?}");
    assert!(decoded.of("run").count() > 0, "run metadata");

    // Where the Rerun CLI is installed, it must accept the saved file too;
    // it refuses a streamed one for the missing footer.
    if let Ok(out) = Command::new("rerun").args(["rrd", "verify"]).arg(&rrd).output() {
        let text = String::from_utf8_lossy(&out.stdout) + String::from_utf8_lossy(&out.stderr);
        if sink == "save" {
            assert!(out.status.success(), "rerun rrd verify: {text}");
        } else {
            assert!(text.contains("Missing RRD footer"), "rerun rrd verify: {text}");
        }
    }
    let _ = std::fs::remove_dir_all(&keep);
}

#[test]
fn killing_the_recorder_leaves_the_loop_unaffected() {
    // Long enough that the kill lands mid-run: lockstep with the recorder
    // runs at some 40,000 ticks/s here.
    let s = dip(120.0);
    let run = launch(&s, "lockstep", &["output.record=save:{dir}/run.rrd"]);
    let start = Instant::now();
    let recorder = loop {
        let found = processes_in(&run.domain)
            .into_iter()
            .find(|c| c.split(' ').next().is_some_and(|p| p.ends_with("/recorder")));
        if found.is_some() {
            break found;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "no recorder started");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(recorder.is_some());
    std::thread::sleep(Duration::from_millis(1000));
    // The recorder's own command line (plant-proc's mentions the recorder too).
    let pattern = format!("^[^ ]*/recorder .*--domain[= ]{}( |$)", run.domain);
    let killed = Command::new("pkill").args(["-KILL", "-f", &pattern]).status().expect("pkill");
    assert!(killed.success(), "the recorder was not running");
    let done = run.finish(false);
    assert!(done.output.status.success(), "{}", done.stderr());
    assert!(done.stderr().contains("the recorder ended with status"), "{}", done.stderr());
    let (trace, outcome) = reference::run(&s);
    assert_eq!(done.trace.as_deref(), Some(trace.as_str()), "the loop changed when the recorder died");
    assert_eq!(done.outcome(), &serde_json::to_value(&outcome).expect("JSON"));
}

#[test]
fn bad_recorder_input_is_one_line_and_status_2() {
    let recorder = stack_tests::stack::bin_dir().join("recorder");
    let plant = reference::root().join("plants/dip-cart.toml");
    let cases: [(&[&str], &str); 5] = [
        (&[], "--connect"),
        (&["--save", "/nonexistent/dir/run.rrd"], "--save /nonexistent/dir/run.rrd: its folder does not exist"),
        (&["--save", "x.rrd", "--domain", "a/b"], "--domain"),
        (&["--save", "x.rrd", "--spawn"], "cannot be used with"),
        (&["--connect", "--no-footer"], "--save"),
    ];
    for (flags, expected) in cases {
        let out = Command::new(&recorder).arg("--plant").arg(&plant).args(flags).output().expect("recorder");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(stderr.lines().count() == 1 && stderr.contains(expected), "{flags:?}: {stderr}");
    }
    let out = stack_tests::stack::launcher_refusing(&["output.record=bogus"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.starts_with("pdp-stack: ") && stderr.contains(": output.record: \"bogus\": use save:"), "{stderr}");
}
