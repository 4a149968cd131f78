//! Process sets for the tests: a stack file per run (written from a
//! [`Scenario`]), `pdp-stack run` on the binaries of this build, one domain
//! per run, and the checks that nothing is left behind (no process, no
//! iceoryx2 file).

use std::path::{Path, PathBuf};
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
        let mut cargo = Command::new(env!("CARGO"));
        // The variables cargo sets for this test (CARGO_MANIFEST_DIR,
        // CARGO_PKG_NAME, ...) would reach the build scripts that watch them
        // (ring's does), which would then run again, and everything above
        // them (rerun, the recorder) be rebuilt: in this build and in the
        // next one from a shell. Build as a shell would.
        for (key, _) in std::env::vars_os() {
            let key = key.to_string_lossy();
            let keep = ["CARGO_TARGET_DIR", "CARGO_HOME", "CARGO_TERM_COLOR"].contains(&key.as_ref());
            if (key.starts_with("CARGO_") || key.starts_with("__CARGO")) && !keep {
                cargo.env_remove(key.as_ref());
            }
        }
        let status = cargo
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

/// Starts `pdp-stack run` on the stack file of `s` in `mode` with the
/// `--set KEY=VALUE` overrides `sets`, in a fresh domain, writing the
/// summary and trace to a scratch folder ([`Launched::dir`]; `{dir}` in
/// `sets` is replaced by it).
pub fn launch(s: &Scenario, mode: &str, sets: &[&str]) -> Launched {
    start(s, mode, sets, Some(exclusive()))
}

/// Like [`launch`], a second stack while `first` runs (in a domain of its
/// own; `first` holds the one-stack-at-a-time lock for both).
pub fn launch_alongside(first: &Launched, s: &Scenario, mode: &str, sets: &[&str]) -> Launched {
    assert!(first._one.is_some(), "launched with `launch`");
    start(s, mode, sets, None)
}

/// The stack file of `s` in `mode`, in `domain`, with its summary and
/// trace in `dir`.
pub fn stack_file(s: &Scenario, mode: &str, domain: &str, dir: &Path) -> String {
    let path = |p: &str| toml_str(&root().join(p).display().to_string());
    let initial = s.initial.iter().map(|q| format!("{q:?}")).collect::<Vec<_>>().join(", ");
    let fault = s.fault_nan_from.map_or(String::new(), |n| format!("fault_nan_from = {n}\n"));
    format!(
        "[run]\nmode = \"{mode}\"\nrate_hz = {}\nduration_s = {:?}\ndomain = \"{domain}\"\n\n\
         [plant]\nfile = {}\ninitial = [{initial}]\n\n\
         [controller]\nfile = {}\nvelocity = \"{}\"\n{fault}\n\
         [noise]\nposition_power = {:?}\nvelocity_power = {:?}\nseed = {}\n\n\
         [output]\nsummary = {}\ntrace = {}\n",
        s.rate,
        s.duration,
        path(s.plant),
        path(s.controller),
        velocity_name(s.velocity),
        s.noise_power,
        s.velocity_noise_power,
        s.seed,
        toml_str(&dir.join("summary.json").display().to_string()),
        toml_str(&dir.join("trace.csv").display().to_string()),
    )
}

/// `text` as a TOML string.
fn toml_str(text: &str) -> String {
    format!("{text:?}")
}

/// `pdp-stack` of this build, with `PDP_BIN` pointing at its programs.
pub fn pdp_stack() -> Command {
    let mut cmd = Command::new(bin_dir().join("pdp-stack"));
    cmd.env("PDP_BIN", bin_dir()).current_dir(root());
    cmd
}

fn start(s: &Scenario, mode: &str, sets: &[&str], one: Option<MutexGuard<'static, ()>>) -> Launched {
    let domain = unique_domain(mode);
    let dir = std::env::temp_dir().join(format!("stack-{domain}"));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let file = dir.join("stack.toml");
    std::fs::write(&file, stack_file(s, mode, &domain, &dir)).expect("stack file");
    let sets = sets.iter().flat_map(|a| ["--set".to_owned(), a.replace("{dir}", &dir.display().to_string())]);
    let child = pdp_stack()
        .arg("run")
        .arg(&file)
        .args(sets)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("pdp-stack");
    Launched { child: Some(child), domain, dir, _one: one }
}

/// `controller.velocity`.
fn velocity_name(v: controller_proc::Velocity) -> &'static str {
    match v {
        controller_proc::Velocity::Sensor => "sensor",
        controller_proc::Velocity::Difference => "difference",
    }
}

impl Launched {
    /// The launcher's PID.
    pub fn pid(&self) -> i32 {
        self.child.as_ref().map_or(0, |c| c.id() as i32)
    }

    /// Waits for the launcher without checking what it left behind (one
    /// killed mid-run leaves files for the next run to clean), and removes
    /// the scratch folder.
    pub fn abandon(mut self) -> Output {
        let child = self.child.take().expect("not finished yet");
        let output = child.wait_with_output().expect("pdp-stack");
        let _ = std::fs::remove_dir_all(&self.dir);
        output
    }

    /// Waits for the launcher, reads the summary and trace, removes the
    /// scratch folder unless `keep`, and checks that no process and no
    /// iceoryx2 file of the domain is left.
    pub fn finish(mut self, keep: bool) -> Finished {
        let child = self.child.take().expect("not finished yet");
        let output = child.wait_with_output().expect("pdp-stack");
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

/// Runs `s` in `mode` with the overrides `sets` (see [`launch`]), and
/// checks that nothing is left behind.
pub fn run_stack(s: &Scenario, mode: &str, sets: &[&str]) -> Finished {
    launch(s, mode, sets).finish(false)
}

/// `pdp-stack check` on the stack file of the paper's pendulum with the
/// overrides `sets`, for the checks that refuse a run before anything
/// starts.
pub fn launcher_refusing(sets: &[&str]) -> Output {
    let dir = std::env::temp_dir();
    let file = dir.join(format!("refusing-{}.toml", std::process::id()));
    let text = stack_file(&Scenario::pendulum_pdp(1.0), "lockstep", "t-refusing", &dir);
    std::fs::write(&file, text).expect("stack file");
    let out =
        pdp_stack().arg("check").arg(&file).args(sets.iter().flat_map(|s| ["--set", s])).output().expect("pdp-stack");
    let _ = std::fs::remove_file(&file);
    out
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
/// line has `--domain <domain>` or `--domain=<domain>` (as pdp-stack passes
/// it), but for the launcher.
pub fn stack_processes(domain: &str) -> Vec<(i32, String)> {
    let needles = [format!("--domain\0{domain}\0"), format!("--domain={domain}\0")];
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|n| n.parse().ok()) else { continue };
        if let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) {
            let text = String::from_utf8_lossy(&cmdline).into_owned();
            if needles.iter().any(|n| text.contains(n.as_str())) && !text.contains("pdp-stack") {
                found.push((pid, text));
            }
        }
    }
    found
}
