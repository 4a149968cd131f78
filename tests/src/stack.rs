//! Process sets for the tests: `scripts/run-stack.sh` on the binaries of
//! this build, one domain per run, and the checks that nothing is left
//! behind (no process, no iceoryx2 file).

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, MutexGuard, OnceLock};

use crate::reference::{Scenario, root};

/// The folder of this build's binaries, built once per test process by a
/// nested `cargo build` in the tests' own profile (so the binaries are never
/// stale, and `cargo test --release` reuses the release build).
pub fn bin_dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        // target/<profile>/deps/<test> -> target/<profile>.
        let exe = std::env::current_exe().expect("test executable");
        let dir = exe.ancestors().nth(2).expect("target/<profile>").to_path_buf();
        let release = dir.file_name().is_some_and(|n| n == "release");
        let status = Command::new(env!("CARGO"))
            // scripts/lib/env.sh's BUILD_BINS: one feature set for both.
            .args(["build", "--quiet", "--locked", "--workspace", "--bins"])
            .args(release.then_some("--release"))
            .current_dir(root())
            .status()
            .expect("cargo build");
        assert!(status.success(), "building the stack's binaries failed");
        dir
    })
}

/// One stack at a time: the machine has two cores.
pub fn exclusive() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// A domain name no other test (or test process) uses.
pub fn unique_domain(tag: &str) -> String {
    static COUNT: AtomicU32 = AtomicU32::new(0);
    format!("t{}-{tag}-{}", std::process::id(), COUNT.fetch_add(1, Ordering::SeqCst))
}

/// What a launcher run produced.
#[derive(Debug)]
pub struct Finished {
    /// The domain it ran in.
    pub domain: String,
    /// The launcher's exit status and output.
    pub output: Output,
    /// The summary, if written.
    pub summary: Option<serde_json::Value>,
    /// The trace, if written.
    pub trace: Option<String>,
}

impl Finished {
    /// The launcher's standard error.
    pub fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    /// The summary's deterministic part.
    pub fn outcome(&self) -> &serde_json::Value {
        &self.summary.as_ref().expect("summary written")["outcome"]
    }

    /// The CPU seconds and the percentage of one core that `program`
    /// reported in its closing line.
    pub fn cpu_of(&self, program: &str) -> Option<(f64, f64)> {
        let stderr = self.stderr();
        let line = stderr.lines().find(|l| l.starts_with(&format!("{program}: end of run")))?;
        let after = line.split("cpu ").nth(1)?;
        let cpu: f64 = after.split(' ').next()?.parse().ok()?;
        let share: f64 = after.split('(').nth(1)?.split('%').next()?.parse().ok()?;
        Some((cpu, share))
    }
}

/// A launcher started by [`launch`], not yet finished. Dropped unfinished
/// (a test that panicked), it stops the launcher, which stops its set.
#[derive(Debug)]
pub struct Launched {
    /// The launcher process (until [`Launched::finish`]).
    child: Option<Child>,
    /// The domain it runs in.
    pub domain: String,
    /// Its scratch folder (summary, trace, recordings).
    pub dir: PathBuf,
    _one: Option<MutexGuard<'static, ()>>,
}

/// Starts `scripts/run-stack.sh` for `s` in `mode`, with `extra` flags, in a
/// fresh domain, writing the summary and trace to a scratch folder
/// ([`Launched::dir`]; `{dir}` in `extra` is replaced by it).
pub fn launch(s: &Scenario, mode: &str, extra: &[&str]) -> Launched {
    start(s, mode, extra, Some(exclusive()))
}

/// Like [`launch`], a second stack while `first` runs (in a domain of its
/// own; `first` holds the one-stack-at-a-time lock for both).
pub fn launch_alongside(first: &Launched, s: &Scenario, mode: &str, extra: &[&str]) -> Launched {
    assert!(first._one.is_some(), "launched with `launch`");
    start(s, mode, extra, None)
}

fn start(s: &Scenario, mode: &str, extra: &[&str], one: Option<MutexGuard<'static, ()>>) -> Launched {
    let domain = unique_domain(mode);
    let dir = std::env::temp_dir().join(format!("stack-{domain}"));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let initial = s.initial.iter().map(ToString::to_string).collect::<Vec<_>>().join(",");
    let extra: Vec<String> = extra.iter().map(|a| a.replace("{dir}", &dir.display().to_string())).collect();
    let child = Command::new("bash")
        .arg(root().join("scripts/run-stack.sh"))
        .args(["--plant", s.plant, "--controller", s.controller, "--mode", mode])
        .args(["--rate", &s.rate.to_string(), "--duration", &s.duration.to_string(), "--initial", &initial])
        .args(["--noise-power", &s.noise_power.to_string(), "--seed", &s.seed.to_string()])
        .args(["--velocity-noise-power", &s.velocity_noise_power.to_string()])
        .args(["--velocity", velocity_flag(s.velocity)])
        .args(s.fault_nan_from.iter().flat_map(|n| ["--fault-nan-from".to_owned(), n.to_string()]))
        .args(["--domain", &domain])
        .arg("--summary")
        .arg(dir.join("summary.json"))
        .arg("--trace")
        .arg(dir.join("trace.csv"))
        .args(&extra)
        .env("PDP_BIN", bin_dir())
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run-stack.sh");
    Launched { child: Some(child), domain, dir, _one: one }
}

/// controller-proc's `--velocity` value.
fn velocity_flag(v: controller_proc::Velocity) -> &'static str {
    match v {
        controller_proc::Velocity::Sensor => "sensor",
        controller_proc::Velocity::Difference => "difference",
    }
}

impl Launched {
    /// Waits for the launcher, reads the summary and trace, removes the
    /// scratch folder unless `keep`, and checks that no process and no
    /// iceoryx2 file of the domain is left.
    pub fn finish(mut self, keep: bool) -> Finished {
        let child = self.child.take().expect("not finished yet");
        let output = child.wait_with_output().expect("run-stack.sh");
        let read = |name: &str| std::fs::read_to_string(self.dir.join(name)).ok();
        let finished = Finished {
            summary: read("summary.json").map(|t| serde_json::from_str(&t).expect("summary JSON")),
            trace: read("trace.csv"),
            output,
            domain: self.domain.clone(),
        };
        if !keep {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
        if let Err(left) = leftovers(&finished.domain) {
            panic!("{left}\nlauncher said:\n{}", finished.stderr());
        }
        finished
    }
}

impl Drop for Launched {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
            let _ = child.wait();
        }
    }
}

/// Runs `scripts/run-stack.sh` for `s` in `mode`, with `extra` flags (see
/// [`launch`]), and checks that nothing is left behind.
pub fn run_stack(s: &Scenario, mode: &str, extra: &[&str]) -> Finished {
    launch(s, mode, extra).finish(false)
}

/// `scripts/run-stack.sh` with placeholder required flags and `extra`, for
/// the flag checks that refuse a run before anything starts.
pub fn launcher_refusing(extra: &[&str]) -> Output {
    Command::new("bash")
        .arg(root().join("scripts/run-stack.sh"))
        .args([
            "--plant",
            "p",
            "--controller",
            "c",
            "--mode",
            "wall",
            "--rate",
            "1",
            "--duration",
            "1",
            "--initial",
            "0",
        ])
        .args(extra)
        .env("PDP_BIN", bin_dir())
        .output()
        .expect("run-stack.sh")
}

/// Fails if a process or a file of `domain` is left.
pub fn assert_nothing_left(domain: &str) {
    if let Err(left) = leftovers(domain) {
        panic!("{left}");
    }
}

/// What a run of `domain` left behind, if anything.
fn leftovers(domain: &str) -> Result<(), String> {
    let processes = processes_in(domain);
    if !processes.is_empty() {
        return Err(format!("processes of domain {domain} left running: {processes:?}"));
    }
    let d = bus::Domain::new(domain).expect("test domain");
    let files = bus::cleanup::files_of(&d);
    if !files.is_empty() {
        return Err(format!("files of domain {domain} left: {files:?}"));
    }
    Ok(())
}

/// The processes whose command line has `--domain <domain>`, but for the
/// launcher: their command lines, space-separated.
pub fn processes_in(domain: &str) -> Vec<String> {
    stack_processes(domain).into_iter().map(|(_, cmdline)| cmdline.replace('\0', " ")).collect()
}

/// The PID and the NUL-separated command line of each process whose command
/// line has `--domain <domain>`, but for the launcher.
pub fn stack_processes(domain: &str) -> Vec<(i32, String)> {
    let needle = format!("--domain\0{domain}\0");
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|n| n.parse().ok()) else { continue };
        if let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) {
            let text = String::from_utf8_lossy(&cmdline).into_owned();
            if text.contains(&needle) && !text.contains("run-stack.sh") {
                found.push((pid, text));
            }
        }
    }
    found
}
