//! `recorder`: subscribes to every stream of a run's domain and logs it to
//! Rerun (a live viewer, an `.rrd` file, or a viewer it spawns). See `--help`.

use std::net::{TcpStream, ToSocketAddrs};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use bus::args::BusArgs;
use bus::handshake::await_length;
use bus::message::{Command, Message, PlantEvent, StateSample};
use bus::port::{COMMAND, EVENTS, MAX_BUFFER, MEASUREMENT, SENSOR};
use clap::Parser;
use recorder::mechanism::Mechanism;
use recorder::scene;
use recorder::stream::Recorder;
use rerun::RecordingStream;
use rerun::blueprint::Blueprint;
use rerun::sink::{FileSink, FileSinkOptions};

/// Samples in one drain of the three streams that mean the recorder falls
/// behind (a quarter of each stream's buffer).
const BEHIND: usize = 3 * MAX_BUFFER / 4;
use bus::relay::clock_gone;
use bus::{Bus, nodes, os};
use wire::cli::{Failure, finish};
use wire::{ControllerFile, PlantFile};

/// How long to wait, after the end-of-run event, for the last sensor sample
/// and the last measurement.
const LAST_SAMPLE_GRACE: Duration = Duration::from_millis(500);

/// The default address of a viewer's gRPC endpoint.
const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// The recorder: every stream of a run to the Rerun viewer or an .rrd file.
#[derive(Debug, Parser)]
#[command(version)]
#[command(group(clap::ArgGroup::new("sink").required(true).args(["connect", "save", "spawn"])))]
struct Args {
    /// Stream live to a running viewer (default URL: rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = DEFAULT_URL)]
    connect: Option<String>,
    /// Write an .rrd file.
    #[arg(long, value_name = "FILE.rrd")]
    save: Option<PathBuf>,
    /// With --save: no footer, so memory stays flat on long runs (the
    /// footer's manifest of every chunk stays in memory until the end, about
    /// 30 MB a minute at 1 kHz); `rerun rrd optimize` adds one afterwards.
    #[arg(long)]
    no_footer: bool,
    /// Start a viewer (`rerun` on PATH) and stream to it.
    #[arg(long)]
    spawn: bool,
    /// The recording id, shared by everything logged about this run.
    #[arg(long, value_name = "ID")]
    recording_id: Option<String>,
    /// The plant file of the run (names, and the mechanism to draw).
    #[arg(long, value_name = "FILE")]
    plant: PathBuf,
    /// The controller file of the run (shown with the run's metadata).
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
    /// The tick rate, Hz (sets how often the mechanism is drawn).
    #[arg(long, value_name = "HZ", default_value_t = 1000)]
    rate: u32,
    /// A line of run metadata (mode, noise, seed ...); repeatable.
    #[arg(long, value_name = "TEXT")]
    run_info: Vec<String>,
    /// Milliseconds between two drains of the bus (a lockstep run on one
    /// CPU makes 50,000 ticks a second: 5 ms is 250 of the 1024 samples a
    /// stream's buffer holds).
    #[arg(long, value_name = "MS", default_value_t = 5)]
    drain_every: u64,
    #[command(flatten)]
    bus: BusArgs,
}

fn main() -> ExitCode {
    match wire::cli::parse::<Args>("recorder") {
        Ok(args) => finish("recorder", run(&args)),
        Err(code) => code,
    }
}

fn run(args: &Args) -> Result<(), Failure> {
    let start = Instant::now();
    let plant = PlantFile::load(&args.plant)?;
    let controller = args.controller.as_ref().map(|p| ControllerFile::load(p).map(|c| (p, c))).transpose()?;
    if let Some((path, c)) = &controller {
        c.check_fits(path, plant.dof(), plant.inputs())?;
    }
    if args.no_footer && args.save.is_none() {
        return Err(Failure::input("--no-footer: only with --save FILE.rrd"));
    }
    if !(1..=1000).contains(&args.drain_every) || args.rate == 0 {
        return Err(Failure::input("--drain-every must be 1..1000 ms and --rate positive"));
    }
    let domain = args.bus.domain()?;
    let silence = args.bus.silence()?;
    let recording_id = args.recording_id.clone().unwrap_or_else(|| format!("{}-{}", domain.name(), std::process::id()));
    let mechanism = Mechanism::of(&plant);
    let rec = open_stream(args, &recording_id, scene::blueprint(mechanism.is_some()))?;
    scene::log_styling(&rec, &plant.coordinates(), plant.inputs()).map_err(Failure::failed)?;
    let controller_ref = controller.as_ref().map(|(p, c)| (p.display().to_string(), c));
    let doc = scene::run_document(
        &args.plant.display().to_string(),
        &plant,
        controller_ref.as_ref().map(|(p, c)| (p.as_str(), *c)),
        &args.run_info,
    );
    rec.log_static(scene::RUN, &rerun::TextDocument::from_markdown(doc)).map_err(Failure::failed)?;
    let mut recorder = Recorder::new(rec, plant.dof(), plant.inputs(), args.rate, mechanism);

    os::catch_termination();
    let bus = Bus::join(&domain, nodes::RECORDER).map_err(Failure::failed)?;
    // Every publisher first: an inlet keeps what a publisher sends only
    // from its first connection to it on (`bus::port`), which a recorder
    // asleep on a loaded CPU may reach only after a short run has ended.
    // The measurement last: the plant waits for it, and then the rest exists.
    // (A stack across hosts has the bridge publish the commands here.)
    let waiting = Instant::now();
    let left = || silence.startup.saturating_sub(waiting.elapsed());
    let commander = format!("{} or {}", nodes::CONTROLLER, nodes::BRIDGE);
    await_length(&bus, EVENTS, nodes::PLANT, left()).map_err(Failure::failed)?;
    await_length(&bus, COMMAND, &commander, left()).map_err(Failure::failed)?;
    await_length(&bus, SENSOR, nodes::NOISE, left()).map_err(Failure::failed)?;
    let events = bus.inlet(EVENTS, MAX_BUFFER).map_err(Failure::failed)?;
    let commands = bus.inlet(COMMAND, MAX_BUFFER).map_err(Failure::failed)?;
    let sensors = bus.inlet(SENSOR, MAX_BUFFER).map_err(Failure::failed)?;
    let measurements = bus.inlet(MEASUREMENT, MAX_BUFFER).map_err(Failure::failed)?;
    let mut last_data = Instant::now();
    let mut result = Ok(());
    // One drain of every inlet into the recording: whether the end-of-run
    // event came, whether the last sensor sample and the last measurement
    // came, and how many samples.
    let drain = |r: &mut Recorder| -> Result<(bool, [bool; 2], usize), Failure> {
        let mut end = false;
        let mut last = [false; 2];
        let mut failure = None;
        let mut got = 0;
        let mut keep = |res: rerun::RecordingStreamResult<()>| {
            if let Err(e) = res {
                failure.get_or_insert(e);
            }
        };
        events
            .drain(|e: &Message<'_, PlantEvent>| match r.event(&e.header) {
                Ok(ends) => end |= ends,
                Err(e) => keep(Err(e)),
            })
            .map_err(Failure::failed)?;
        // Sensor before measurement: see `Recorder::sensor`.
        got += sensors
            .drain(|s: &StateSample<'_>| {
                last[0] |= s.is_end_of_run();
                keep(r.sensor(s));
            })
            .map_err(Failure::failed)?;
        got += measurements
            .drain(|s: &StateSample<'_>| {
                last[1] |= s.is_end_of_run();
                keep(r.measurement(s));
            })
            .map_err(Failure::failed)?;
        got += commands.drain(|c: &Command<'_>| keep(r.command(c))).map_err(Failure::failed)?;
        keep(r.send());
        if let Some(e) = failure {
            wire::say!("recorder: rerun: {e} (logging continues)");
        }
        Ok((end, last, got))
    };
    // noise-proc forwards the plant's last sample after the plant announced
    // the end, so that sample can come a drain later: wait for it a moment
    // (it never comes if noise-proc died). The plant's own last measurement
    // too: each process sends the stream's sample after it woke the next
    // (`bus::Outlet::follow`), so noise-proc's can come first.
    let (mut ended, mut last_done) = (None::<Instant>, [false; 2]);
    let mut behind = false;
    loop {
        // A drain that found its buffers a quarter full is followed by
        // another at once: a fast lockstep run (40,000 ticks/s) fills them
        // within one interval, and the drain itself takes time.
        if !behind {
            std::thread::sleep(Duration::from_millis(args.drain_every));
        }
        match drain(&mut recorder) {
            Ok((end, last, got)) => {
                behind = got >= BEHIND;
                if end {
                    ended.get_or_insert_with(Instant::now);
                }
                last_done = [last_done[0] | last[0], last_done[1] | last[1]];
                if ended.is_some_and(|t| last_done == [true; 2] || t.elapsed() > LAST_SAMPLE_GRACE) {
                    break;
                }
                if got > 0 {
                    last_data = Instant::now();
                }
            }
            Err(e) => {
                result = Err(e);
                break;
            }
        }
        if os::termination_requested() {
            break;
        }
        let received = recorder.counts().measurement.received;
        if ended.is_none() && received > 0 && clock_gone(&domain, nodes::PLANT, last_data.elapsed()) {
            result = Err(Failure::failed(format!(
                "{}: gone without announcing the end of the run (after {received} measurements): closing the recording",
                nodes::PLANT
            )));
            break;
        }
        let limit = if received == 0 { silence.startup } else { silence.running };
        if last_data.elapsed() > limit {
            wire::say!("recorder: no data for {:.1} s: stopping", limit.as_secs_f64());
            break;
        }
    }
    let counts = recorder.counts();
    if let Err(e) = recorder.stream().flush_with_timeout(Duration::from_secs(10)) {
        wire::say!("recorder: the last data may be missing: {e}");
    }
    let usage = os::usage();
    wire::say!(
        "recorder: recording {recording_id:?}: {} measurements ({} missing), {} sensor samples ({} missing), {} commands ({} missing), {} events; cpu {:.3} s over {:.2} s",
        counts.measurement.received,
        counts.measurement.lost,
        counts.sensor.received,
        counts.sensor.lost,
        counts.command.received,
        counts.command.lost,
        counts.events,
        usage.cpu_s,
        start.elapsed().as_secs_f64()
    );
    result
}

/// The Rerun stream of the chosen sink. A viewer that is not listening gets
/// a warning and a disabled stream, never a stalled recorder.
fn open_stream(args: &Args, recording_id: &str, layout: Blueprint) -> Result<RecordingStream, Failure> {
    let name = match &args.controller {
        Some(c) => format!("{} on {}", stem(c), stem(&args.plant)),
        None => stem(&args.plant),
    };
    let builder = rerun::RecordingStreamBuilder::new(scene::APPLICATION_ID)
        .recording_id(recording_id)
        .recording_name(name)
        // recording_id() turns the recording's properties (name, start) off;
        // the recorder is the one process of the run that sends them.
        .send_properties(true)
        .with_blueprint(layout);
    if let Some(path) = &args.save {
        if path.parent().is_some_and(|d| !d.as_os_str().is_empty() && !d.is_dir()) {
            return Err(Failure::input(format!("--save {}: its folder does not exist", path.display())));
        }
        // The footer's manifest grows without bound (rerun #12623): a soak
        // of the recorder showed 30 MB a minute. Without it the file is
        // complete, but tools that index it (`rerun rrd verify`) refuse it.
        let sink = FileSink::with_options(path, FileSinkOptions { write_footer: !args.no_footer })
            .map_err(|e| Failure::failed(format!("--save {}: {e}", path.display())))?;
        return builder.set_sinks((sink,)).map_err(|e| Failure::failed(format!("--save {}: {e}", path.display())));
    }
    if args.spawn {
        return builder.spawn().map_err(|e| Failure::failed(format!("--spawn: {e} (is `rerun` on PATH?)")));
    }
    let url = args.connect.as_deref().unwrap_or(DEFAULT_URL);
    if !listening(url) {
        wire::say!(
            "recorder: warning: no viewer is listening at {url}: nothing will be recorded (start `rerun` first, or use --save FILE.rrd)"
        );
        return Ok(RecordingStream::disabled());
    }
    builder.connect_grpc_opts(url).map_err(|e| Failure::input(format!("--connect {url}: {e}")))
}

/// A file's name without folder and extension.
fn stem(path: &std::path::Path) -> String {
    path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned())
}

/// Whether something accepts TCP connections at the host and port of `url`.
fn listening(url: &str) -> bool {
    let rest = url.split("://").nth(1).unwrap_or(url);
    let host_port = rest.split('/').next().unwrap_or(rest);
    let Ok(mut addrs) = host_port.to_socket_addrs() else { return false };
    addrs.any(|a| TcpStream::connect_timeout(&a, Duration::from_millis(300)).is_ok())
}
