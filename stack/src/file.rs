//! The stack file: one run of the process set, in strict TOML. Every table
//! and field is documented here and in `stacks/README.md`; an unknown one is
//! refused with its line and column. Paths in a file are relative to the
//! file's folder; paths given on the command line (`--set`, `--summary`,
//! `--record`) to the current directory.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use wire::cli::Failure;

/// A stack file, parsed (not yet checked against the plant and controller
/// files: [`crate::check`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StackFile {
    /// How the run keeps time, how long it runs, and in which domain.
    pub run: RunSection,
    /// The plant simulator (`plant-proc`), the clock master.
    pub plant: PlantSection,
    /// The controller (`controller-proc`).
    pub controller: ControllerSection,
    /// The sensor-noise injector (`noise-proc`).
    #[serde(default)]
    pub noise: NoiseSection,
    /// What the run writes: summary, traces, recording.
    #[serde(default)]
    pub output: OutputSection,
    /// Restarts of a process that dies mid-run.
    #[serde(default)]
    pub supervision: SupervisionSection,
    /// CPUs, priority and wake path.
    #[serde(default)]
    pub placement: PlacementSection,
    /// The plant's and the controller's hosts, for a stack across two
    /// computers (none: one host runs it all).
    pub hosts: Option<HostsSection>,
}

/// `[hosts]`: where each side of the loop runs. The plant's host runs
/// plant-proc, noise-proc (the noise belongs to the sensor) and the
/// recorder; the controller's host runs controller-proc; a bridge on each
/// (`pdp-bridge`) carries the sensor samples and the commands over TCP.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostsSection {
    /// The plant's host: a name or an address that resolves.
    pub plant: String,
    /// The controller's host.
    pub controller: String,
    /// The TCP port each bridge listens on.
    #[serde(default = "default_port")]
    pub port: u16,
    /// Extra one-way delay each bridge adds to what it receives, us (a
    /// slower network, for studies; default 0).
    #[serde(default)]
    pub added_delay_us: u64,
}

fn default_port() -> u16 {
    7447
}

/// `[run]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// `wall`, `lockstep` or `replay`.
    pub mode: Mode,
    /// Ticks per second (must divide 1e9).
    pub rate_hz: u32,
    /// Simulated seconds.
    pub duration_s: f64,
    /// The bus domain (letters, digits, '-'); default: the file's name.
    pub domain: Option<String>,
    /// A label for the summary.
    pub label: Option<String>,
    /// Mode `replay`: the timing trace (or synthetic model output) to replay.
    pub replay: Option<PathBuf>,
}

/// `run.mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Absolute-deadline pacing on the wall clock.
    Wall,
    /// Tick k published, command k awaited: deterministic.
    Lockstep,
    /// Lockstep under a recorded or synthetic timing trace.
    Replay,
}

impl Mode {
    /// The name plant-proc's `--mode` takes.
    pub fn name(self) -> &'static str {
        match self {
            Self::Wall => "wall",
            Self::Lockstep => "lockstep",
            Self::Replay => "replay",
        }
    }
}

/// `[plant]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// The plant file (`plants/*.toml`).
    pub file: PathBuf,
    /// Initial positions, one per coordinate.
    pub initial: Vec<f64>,
    /// Consecutive missed commands that trip the watchdog (W).
    #[serde(default = "default_watchdog")]
    pub watchdog_ticks: u32,
    /// The safe state: `zero` input or `hold` the last.
    pub safe_state: Option<String>,
    /// After a trip: `resume` control or `stay` safe.
    pub after_trip: Option<String>,
    /// Command values beyond [-U, U] are clamped to it (and counted).
    pub input_limit: Option<f64>,
}

fn default_watchdog() -> u32 {
    20
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// The controller file (`controllers/*.toml`, from `pdp-design`).
    pub file: PathBuf,
    /// A plain LQR law's velocities: `sensor` or `difference`.
    #[serde(default = "default_velocity")]
    pub velocity: String,
    /// Saturate every input to [-U, U].
    pub saturation: Option<f64>,
    /// Fault injection: NaN commands from this tick on.
    pub fault_nan_from: Option<u64>,
}

fn default_velocity() -> String {
    "sensor".to_owned()
}

/// `[noise]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSection {
    /// Position noise power (PSD height; 0: none).
    #[serde(default)]
    pub position_power: f64,
    /// Velocity noise power.
    #[serde(default)]
    pub velocity_power: f64,
    /// Hold time of a noise sample, s; default: one tick.
    pub sample_time_s: Option<f64>,
    /// Seed of the noise streams.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_seed() -> u64 {
    1
}

impl Default for NoiseSection {
    fn default() -> Self {
        Self { position_power: 0.0, velocity_power: 0.0, sample_time_s: None, seed: default_seed() }
    }
}

/// `[output]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// The run summary (JSON).
    pub summary: Option<PathBuf>,
    /// The per-tick trace (CSV).
    pub trace: Option<PathBuf>,
    /// The compact timing trace (for replay and the timing models).
    pub timing_trace: Option<PathBuf>,
    /// Steady-state statistics from this simulated second on.
    pub window_start_s: Option<f64>,
    /// The recorder: `none`, `save:FILE.rrd`, `stream:FILE.rrd`, `connect`,
    /// `connect:URL` or `spawn`.
    pub record: Option<String>,
    /// Milliseconds between two drains of the bus by the recorder.
    pub record_drain_ms: Option<u64>,
}

/// `[supervision]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupervisionSection {
    /// Processes started again when they die mid-run: `controller`, `noise`.
    #[serde(default)]
    pub restart: Vec<String>,
    /// At most this many restarts of each.
    #[serde(default = "default_max_restarts")]
    pub max_restarts: u32,
}

fn default_max_restarts() -> u32 {
    3
}

impl Default for SupervisionSection {
    fn default() -> Self {
        Self { restart: Vec::new(), max_restarts: default_max_restarts() }
    }
}

/// `[placement]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementSection {
    /// `none`, `one` (the loop on the first CPU, the recorder on the last:
    /// the measured best, docs/latency.md) or `split`; default `one`.
    pub preset: Option<String>,
    /// Every process on these CPUs (`0`, `0,1`, `0-1`), over the preset.
    pub cpus: Option<String>,
    /// plant-proc's CPUs, over `cpus` and the preset.
    pub plant: Option<String>,
    /// noise-proc's CPUs.
    pub noise: Option<String>,
    /// controller-proc's CPUs.
    pub controller: Option<String>,
    /// The recorder's CPUs.
    pub recorder: Option<String>,
    /// SCHED_FIFO and mlockall for the plant (refusals are reported).
    #[serde(default)]
    pub rt: bool,
    /// How the processes wake each other: `futex`, `fd-poll`, `timed-wait`.
    pub wake_path: Option<String>,
    /// The processes' time slices: `chain` (each process of the loop asks
    /// for a shorter slice than the one that wakes it, so it runs at once:
    /// the measured best, docs/latency.md) or `kernel` (the kernel's
    /// default for all); default `chain`.
    pub slices: Option<String>,
}

/// The fields that hold a path (or, for `output.record`, a sink with one).
const PATH_FIELDS: [&str; 6] =
    ["plant.file", "controller.file", "run.replay", "output.summary", "output.trace", "output.timing_trace"];

/// A stack file as read, with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The file (as given).
    pub path: PathBuf,
    /// Its content, overrides applied, paths made absolute or
    /// relative to the current directory.
    pub stack: StackFile,
}

impl Loaded {
    /// The domain: `run.domain`, or the file's name (`stack-PID` for a
    /// stack read from standard input).
    pub fn domain(&self) -> String {
        let stem = self.path.file_stem().filter(|_| self.path != Path::new("-"));
        let stem = stem.map(|s| s.to_string_lossy().into_owned());
        self.stack.run.domain.clone().or(stem).unwrap_or_else(|| format!("stack-{}", std::process::id()))
    }
}

/// Reads `path` (`-`: standard input, its paths the current directory's),
/// applies each `key=value` of `sets` (in order), and resolves
/// the paths. Errors name the file with line and column, or the `--set`.
pub fn load(path: &Path, sets: &[String]) -> Result<Loaded, Failure> {
    let text =
        if path == Path::new("-") { std::io::read_to_string(std::io::stdin()) } else { std::fs::read_to_string(path) }
            .map_err(|e| Failure::input(format!("{}: cannot read the stack file: {e}", path.display())))?;
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| located(path, &text, &e))?;
    // What is wrong with the file as written, with its line and column: an
    // unknown or mistyped field is refused even if a --set follows; a
    // missing one may come from a --set.
    let as_written = toml::from_str::<StackFile>(&text).err();
    if let Some(e) = as_written.as_ref().filter(|e| sets.is_empty() || !is_missing(e)) {
        return Err(located(path, &text, e));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    resolve_paths(&mut table, |p| base.join(p));
    for set in sets {
        // Its table alone, before and after: a wrong type or an unknown
        // field that the set brings there is its fault, and shows before
        // any missing field, which a later --set may give (the whole file
        // would report another table's missing field first). One that the
        // file already had is the file's, reported with its place below.
        let name = set.trim_start().split(['.', '=']).next().unwrap_or_default().trim().to_owned();
        let alone = |t: &toml::Table| -> Option<String> {
            let section: toml::Table = t.get(&name).map(|v| (name.clone(), v.clone())).into_iter().collect();
            typed(&section).err().filter(|e| !is_missing(e)).map(|e| e.message().trim_end().to_owned())
        };
        let before = alone(&table);
        apply(&mut table, set)?;
        if let Some(why) = alone(&table)
            && before.is_none()
        {
            return Err(Failure::input(format!("--set {set}: {why}")));
        }
    }
    let merged = toml::to_string(&table).expect("a table serializes");
    let stack = toml::from_str(&merged).map_err(|e: toml::de::Error| {
        let (message, table) = (e.message().trim_end(), table_at(&merged, &e));
        match &as_written {
            // The same error as in the file as written: there, with its place.
            Some(w) if w.message().trim_end() == message && table_at(&text, w) == table => located(path, &text, w),
            _ => Failure::input(format!(
                "{}: {message}{}",
                path.display(),
                table.map_or(String::new(), |t| format!(" in {t}"))
            )),
        }
    })?;
    Ok(Loaded { path: path.to_owned(), stack })
}

/// Whether `e` is a missing field (which a later `--set` may give).
fn is_missing(e: &toml::de::Error) -> bool {
    e.message().starts_with("missing field")
}

fn typed(table: &toml::Table) -> Result<StackFile, toml::de::Error> {
    toml::from_str(&toml::to_string(table).expect("a table serializes"))
}

/// The `[table]` an error in `text` lies in (a missing field's error spans
/// its table, from the header).
fn table_at(text: &str, e: &toml::de::Error) -> Option<String> {
    let start = e.span()?.start.min(text.len());
    let header = text[start..].lines().next().filter(|l| l.starts_with('['));
    let header = header.or_else(|| text[..start].lines().rev().find(|l| l.starts_with('[')));
    header.map(|h| h.trim().to_owned())
}

/// `FILE:LINE:COLUMN: message` for a TOML error in `text`.
fn located(path: &Path, text: &str, e: &toml::de::Error) -> Failure {
    let message = e.message().trim_end();
    match e.span() {
        Some(span) if span.start <= text.len() => {
            let before = &text[..span.start];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            // A missing field is reported at its table's header: name it.
            let header = text[span.start..].lines().next().filter(|l| l.starts_with('['));
            let table = header.map_or(String::new(), |h| format!(" in {}", h.trim()));
            Failure::input(format!("{}:{line}:{column}: {message}{table}", path.display()))
        }
        _ => Failure::input(format!("{}: {message}", path.display())),
    }
}

/// The fields whose value is text: `--set` takes `placement.cpus=0` or
/// `run.label=1` as the string, not as a number.
const TEXT_FIELDS: [&str; 23] = [
    "run.mode",
    "run.domain",
    "run.label",
    "run.replay",
    "plant.file",
    "plant.safe_state",
    "plant.after_trip",
    "controller.file",
    "controller.velocity",
    "output.summary",
    "output.trace",
    "output.timing_trace",
    "output.record",
    "placement.preset",
    "placement.cpus",
    "placement.plant",
    "placement.noise",
    "placement.controller",
    "placement.recorder",
    "placement.wake_path",
    "placement.slices",
    "hosts.plant",
    "hosts.controller",
];

/// `--set key.path=value`: a text field takes the value as it is; any other
/// field takes it as TOML (`[0.1, 0.2]`, `true`, `3`), or else as a string
/// (which the field's type then refuses). An empty value removes the
/// field (back to its default).
fn apply(table: &mut toml::Table, set: &str) -> Result<(), Failure> {
    let bad = |why: &str| Failure::input(format!("--set {set}: {why}"));
    let (key, raw) = set.split_once('=').ok_or_else(|| bad("use KEY=VALUE (KEY a dotted path: run.rate_hz)"))?;
    let parts: Vec<&str> = key.trim().split('.').collect();
    if parts.len() != 2 || parts.iter().any(|p| p.is_empty()) {
        return Err(bad("KEY is TABLE.FIELD (run.rate_hz, plant.initial, placement.cpus)"));
    }
    let text = TEXT_FIELDS.contains(&key.trim());
    let value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .filter(|_| !text)
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_owned()));
    let section = table.entry(parts[0]).or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let section = section.as_table_mut().ok_or_else(|| bad(&format!("{} is not a table", parts[0])))?;
    if raw.is_empty() {
        section.remove(parts[1]);
        return Ok(());
    }
    section.insert(parts[1].to_owned(), value);
    // A path on the command line is the current directory's.
    let cwd = std::env::current_dir().unwrap_or_default();
    resolve_field(parts[0], parts[1], section.get_mut(parts[1]).expect("inserted"), &|p| cwd.join(p));
    Ok(())
}

/// Makes every relative path field of `table` `base(path)`: a path
/// already absolute is left as it is.
fn resolve_paths(table: &mut toml::Table, base: impl Fn(&Path) -> PathBuf) {
    for (section, fields) in table.iter_mut() {
        if let Some(fields) = fields.as_table_mut() {
            for (key, value) in fields.iter_mut() {
                resolve_field(section, key, value, &base);
            }
        }
    }
}

/// `section.key = value` with a relative path in it made `base(path)`.
fn resolve_field(section: &str, key: &str, value: &mut toml::Value, base: &dyn Fn(&Path) -> PathBuf) {
    let toml::Value::String(s) = value else { return };
    let fix = |s: &str| {
        let p = Path::new(s);
        if p.is_absolute() { s.to_owned() } else { tidy(&base(p)).display().to_string() }
    };
    let field = format!("{section}.{key}");
    if PATH_FIELDS.contains(&field.as_str()) {
        *s = fix(s);
    } else if field == "output.record" {
        for kind in ["save:", "stream:"] {
            if let Some(file) = s.strip_prefix(kind).filter(|f| !f.is_empty()) {
                *s = format!("{kind}{}", fix(file));
            }
        }
    }
}

/// `path` with its `dir/..` pairs taken out (`stacks/../plants/x.toml` is
/// `plants/x.toml`), as long as the path says so lexically.
fn tidy(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir
                if matches!(out.components().next_back(), Some(std::path::Component::Normal(_))) =>
            {
                out.pop();
            }
            other => out.push(other),
        }
    }
    if out.as_os_str().is_empty() { PathBuf::from(".") } else { out }
}
