//! Everything about a stack that can be known before a process starts: the
//! files exist and fit each other (the controller's sizes and delay against
//! the plant and the tick rate), the ranges, the domain name, the CPUs. The
//! result is the [`Stack`]: the processes to start, with their arguments.

use std::path::Path;

use bus::Domain;
use clap::ValueEnum;
use wire::cli::Failure;
use wire::law::{ControlLaw, DelayRounding};
use wire::{ControllerFile, PlantFile};

use crate::file::{Loaded, Mode, StackFile};
use crate::placement::{Placement, Role};

/// A checked stack: what `run` starts and `graph` draws.
#[derive(Debug, Clone)]
pub struct Stack {
    /// The stack file.
    pub file: Loaded,
    /// Its domain.
    pub domain: Domain,
    /// The plant's coordinates (names, from the plant file).
    pub coordinates: Vec<String>,
    /// The plant's inputs.
    pub inputs: usize,
    /// The controller's delay line, in ticks (PDP), if any.
    pub taps: Option<usize>,
    /// The processes, in start order: the clock master first.
    pub processes: Vec<Process>,
}

/// One process of a stack.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Process {
    /// Its part in the set.
    pub role: Role,
    /// Its arguments (the program is [`Role::program`]).
    pub args: Vec<String>,
}

impl Stack {
    /// The process of `role`, if the stack has one.
    pub fn process(&self, role: Role) -> Option<&Process> {
        self.processes.iter().find(|p| p.role == role)
    }

    /// Whether the run records (has a recorder).
    pub fn records(&self) -> bool {
        self.process(Role::Recorder).is_some()
    }

    /// How long a dead peer's absence takes to reach the plant's safe state:
    /// W + 20 ticks, at least 0.1 s (the launcher waits this long before a
    /// restart or a stop).
    pub fn grace(&self) -> std::time::Duration {
        let s = &self.file.stack;
        let ticks = f64::from(s.plant.watchdog_ticks) + 20.0;
        std::time::Duration::from_secs_f64((ticks / f64::from(s.run.rate_hz)).max(0.1))
    }
}

/// Checks `file` and plans its processes.
pub fn check(file: Loaded) -> Result<Stack, Failure> {
    let at = |field: &str, why: String| Failure::input(format!("{}: {field}: {why}", file.path.display()));
    let s = &file.stack;
    let domain = Domain::new(&file.domain())
        .map_err(|e| at("run.domain", e.trim_start_matches("--domain ").to_owned()))?
        .with_wake_path(wake_path(s).map_err(|why| at("placement.wake_path", why))?);
    check_run(s).map_err(|(field, why)| at(field, why))?;
    let plant_path = &s.plant.file;
    let plant = PlantFile::load(plant_path)?;
    if s.plant.initial.len() != plant.dof() {
        let why =
            format!("{} values for the {} coordinates of {}", s.plant.initial.len(), plant.dof(), plant_path.display());
        return Err(at("plant.initial", why));
    }
    check_shared_memory(plant.dof(), plant.inputs()).map_err(|why| at("plant.file", why))?;
    let controller = ControllerFile::load(&s.controller.file)?;
    controller.check_fits(&s.controller.file, plant.dof(), plant.inputs())?;
    let law = ControlLaw::new(&controller, f64::from(s.run.rate_hz), DelayRounding::Refuse).map_err(|e| {
        at("controller.file", format!("{} at run.rate_hz = {}: {e}", s.controller.file.display(), s.run.rate_hz))
    })?;
    if s.controller.velocity == "difference" {
        law.clone().differencing().map_err(|e| at("controller.velocity", format!("difference: {e}")))?;
    }
    let placement = Placement::of(&s.placement).map_err(|(field, why)| at(field, why))?;
    let processes = plan(s, &domain, &placement);
    Ok(Stack { file, domain, coordinates: plant.coordinates(), inputs: plant.inputs(), taps: law.taps(), processes })
}

/// The wake path named in `placement.wake_path` (default lane).
fn wake_path(s: &StackFile) -> Result<bus::WakePath, String> {
    match &s.placement.wake_path {
        None => Ok(bus::WakePath::default()),
        Some(name) => bus::WakePath::from_str(name, false).map_err(|_| {
            let names: Vec<String> = bus::WakePath::value_variants()
                .iter()
                .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_owned()))
                .collect();
            format!("{name:?}: use one of {}", names.join(", "))
        }),
    }
}

type Refusal = (&'static str, String);

/// The ranges and choices that need no other file.
fn check_run(s: &StackFile) -> Result<(), Refusal> {
    let positive = |field: &'static str, v: f64| {
        if v > 0.0 && v.is_finite() { Ok(()) } else { Err((field, format!("{v}: must be a positive number"))) }
    };
    let one_of = |field: &'static str, v: &Option<String>, names: &[&str]| match v {
        Some(v) if !names.contains(&v.as_str()) => Err((field, format!("{v:?}: use one of {}", names.join(", ")))),
        _ => Ok(()),
    };
    let rate = s.run.rate_hz;
    if rate == 0 || 1_000_000_000 % rate != 0 {
        return Err(("run.rate_hz", format!("{rate}: must divide 1e9 (a period of whole nanoseconds)")));
    }
    positive("run.duration_s", s.run.duration_s)?;
    // The plant runs whole ticks: the run ends at round(duration * rate).
    let ticks = (s.run.duration_s * f64::from(rate)).round();
    if ticks < 1.0 {
        return Err(("run.duration_s", format!("{}: shorter than one tick", s.run.duration_s)));
    }
    let end = ticks / f64::from(rate);
    match (s.run.mode, &s.run.replay) {
        (Mode::Replay, None) => return Err(("run.replay", "mode replay needs the timing trace to replay".into())),
        (Mode::Replay, Some(p)) if !p.is_file() => {
            return Err(("run.replay", format!("{}: no such file", p.display())));
        }
        (Mode::Wall | Mode::Lockstep, Some(_)) => return Err(("run.replay", "only with mode replay".into())),
        _ => {}
    }
    if let Some(bad) = s.plant.initial.iter().find(|q| !q.is_finite()) {
        return Err(("plant.initial", format!("{bad}: every value must be finite")));
    }
    one_of("plant.safe_state", &s.plant.safe_state, &["zero", "hold"])?;
    one_of("plant.after_trip", &s.plant.after_trip, &["resume", "stay"])?;
    s.plant.input_limit.map_or(Ok(()), |u| positive("plant.input_limit", u))?;
    one_of("controller.velocity", &Some(s.controller.velocity.clone()), &["sensor", "difference"])?;
    s.controller.saturation.map_or(Ok(()), |u| positive("controller.saturation", u))?;
    for (field, p) in
        [("noise.position_power", s.noise.position_power), ("noise.velocity_power", s.noise.velocity_power)]
    {
        if !(p >= 0.0 && p.is_finite()) {
            return Err((field, format!("{p}: must be 0 or a positive number")));
        }
    }
    s.noise.sample_time_s.map_or(Ok(()), |t| positive("noise.sample_time_s", t))?;
    let sample_time = s.noise.sample_time_s.unwrap_or(1.0 / f64::from(rate));
    if sample_time < 1e-6 {
        return Err(("noise.sample_time_s", format!("{sample_time}: noise-proc holds a sample at least 1 us")));
    }
    if let Some(w) = s.output.window_start_s
        && !(w >= 0.0 && w < end)
    {
        return Err(("output.window_start_s", format!("{w}: must be in [0, {end}) s, the run's ticks")));
    }
    let sink = s.output.record.as_deref().map(recorder_sink).transpose().map_err(|why| ("output.record", why))?;
    if let Some(ms) = s.output.record_drain_ms {
        if !(1..=1000).contains(&ms) {
            return Err(("output.record_drain_ms", format!("{ms}: must be 1 to 1000 ms")));
        }
        // No sink flags, no recorder (as `processes` decides).
        if sink.is_none_or(|flags| flags.is_empty()) {
            return Err(("output.record_drain_ms", format!("{ms}: there is no recorder (set output.record)")));
        }
    }
    for name in &s.supervision.restart {
        one_of("supervision.restart", &Some(name.clone()), &["controller", "noise"])?;
    }
    Ok(())
}

/// The recorder's sink flags for `output.record` (none for `none`).
fn recorder_sink(record: &str) -> Result<Vec<String>, String> {
    let file = |s: &str| s.to_owned();
    Ok(match record.split_once(':').unwrap_or((record, "")) {
        ("none", "") => Vec::new(),
        ("save", f) if !f.is_empty() => vec![format!("--save={}", file(f))],
        ("stream", f) if !f.is_empty() => vec![format!("--save={}", file(f)), "--no-footer".into()],
        ("connect", "") => vec!["--connect".into()],
        ("connect", url) => vec![format!("--connect={url}")],
        ("spawn", "") => vec!["--spawn".into()],
        _ => {
            return Err(format!("{record:?}: use save:FILE.rrd, stream:FILE.rrd, connect, connect:URL, spawn or none"));
        }
    })
}

/// The processes of a checked stack file, the clock master first. Every
/// value goes as `--flag=value`, so that none is taken for a flag.
fn plan(s: &StackFile, domain: &Domain, placement: &Placement) -> Vec<Process> {
    let show = |p: &Path| p.display().to_string();
    let rate = s.run.rate_hz.to_string();
    let mut common = vec![format!("--domain={}", domain.name())];
    if let Some(w) = &s.placement.wake_path {
        common.push(format!("--wake-path={w}"));
    }
    let sink = s.output.record.as_deref().map(recorder_sink).transpose().ok().flatten().unwrap_or_default();
    let with = |role: Role, mut args: Vec<String>| {
        args.extend(common.iter().cloned());
        if let Some(cpus) = placement.cpus(role) {
            args.push(format!("--cpu={cpus}"));
        }
        if let Some(us) = placement.slice_us(role) {
            args.push(format!("--slice-us={us}"));
        }
        Process { role, args }
    };
    let initial = s.plant.initial.iter().map(ToString::to_string).collect::<Vec<_>>().join(",");
    let mut plant = vec![format!("--plant={}", show(&s.plant.file)), format!("--rate={rate}")];
    plant.extend([format!("--duration={}", s.run.duration_s), format!("--mode={}", s.run.mode.name())]);
    plant.extend([format!("--initial={initial}"), format!("--watchdog={}", s.plant.watchdog_ticks)]);
    let optional = [
        ("--safe-state", s.plant.safe_state.clone()),
        ("--after-trip", s.plant.after_trip.clone()),
        ("--input-limit", s.plant.input_limit.map(|u| u.to_string())),
        ("--replay", s.run.replay.as_deref().map(show)),
        ("--summary", s.output.summary.as_deref().map(show)),
        ("--trace", s.output.trace.as_deref().map(show)),
        ("--timing-trace", s.output.timing_trace.as_deref().map(show)),
        ("--window-start", s.output.window_start_s.map(|w| w.to_string())),
        ("--label", s.run.label.clone()),
    ];
    plant.extend(optional.into_iter().filter_map(|(flag, v)| v.map(|v| format!("{flag}={v}"))));
    if s.placement.rt {
        plant.push("--rt".into());
    }
    if !sink.is_empty() {
        plant.push("--wait-for-recorder".into());
    }
    let mut controller =
        vec![format!("--controller={}", show(&s.controller.file)), format!("--plant={}", show(&s.plant.file))];
    controller.extend([format!("--rate={rate}"), format!("--velocity={}", s.controller.velocity)]);
    controller.extend(s.controller.saturation.map(|u| format!("--saturation={u}")));
    controller.extend(s.controller.fault_nan_from.map(|n| format!("--fault-nan-from={n}")));
    let sample_time = s.noise.sample_time_s.unwrap_or(1.0 / f64::from(s.run.rate_hz));
    let noise = vec![
        format!("--position-noise-power={}", s.noise.position_power),
        format!("--velocity-noise-power={}", s.noise.velocity_power),
        format!("--sample-time={sample_time}"),
        format!("--seed={}", s.noise.seed),
    ];
    let mut processes = vec![with(Role::Plant, plant), with(Role::Controller, controller), with(Role::Noise, noise)];
    if !sink.is_empty() {
        let mut recorder = sink;
        recorder
            .extend([format!("--plant={}", show(&s.plant.file)), format!("--controller={}", show(&s.controller.file))]);
        recorder.extend([format!("--rate={rate}"), format!("--recording-id={}", domain.name())]);
        recorder.extend(s.output.record_drain_ms.map(|ms| format!("--drain-every={ms}")));
        let from = s.plant.initial.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ");
        let info = [
            format!("mode {}, {} Hz, {} s from q = ({from})", s.run.mode.name(), s.run.rate_hz, s.run.duration_s),
            format!(
                "sensor noise: position power {}, velocity power {}, sample time {sample_time} s, seed {}",
                s.noise.position_power, s.noise.velocity_power, s.noise.seed
            ),
        ];
        recorder.extend(info.into_iter().map(|i| format!("--run-info={i}")));
        processes.push(with(Role::Recorder, recorder));
    }
    processes
}

/// Refuses a plant whose samples would not fit in `/dev/shm`: the
/// measurement's and the sensor's outlets, the command's, and 8 MiB for the connections and events
/// (measured: about 1 MiB a connection). Samples are sized by the plant, so
/// a large one fills a small `/dev/shm` (a container's 64 MiB) only at
/// start; this says so before anything starts.
fn check_shared_memory(dof: usize, inputs: usize) -> Result<(), String> {
    use bus::message::{CommandHeader, StateHeader};
    use bus::port::outlet_bytes;
    // The measurement's and the sensor's outlets are alike.
    let need = 2 * outlet_bytes::<StateHeader>(2 * dof) + outlet_bytes::<CommandHeader>(inputs) + (8 << 20);
    match bus::os::free_bytes("/dev/shm") {
        Some(free) if (need as u64) > free => Err(format!(
            "a plant of {dof} coordinates needs about {} MiB of shared memory for its samples, and /dev/shm has {} MiB free",
            need >> 20,
            free >> 20
        )),
        _ => Ok(()),
    }
}
