//! Process sets for the tests: `scripts/run-stack.sh` on the binaries of
//! this build, one domain per run, and the checks that nothing is left
//! behind (no process, no iceoryx2 file).

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, MutexGuard, OnceLock};

use crate::reference::{Scenario, root};

/// The folder of this build's binaries, built once per test process (a
/// nested `cargo build`, so the binaries are never stale).
pub fn bin_dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let status = Command::new(env!("CARGO"))
            .args(["build", "--quiet", "--locked", "--bins"])
            .args([
                "-p",
                "plant-proc",
                "-p",
                "noise-proc",
                "-p",
                "controller-proc",
                "-p",
                "wire",
                "--features",
                "wire/bus",
            ])
            .current_dir(root())
            .status()
            .expect("cargo build");
        assert!(status.success(), "building the stack's binaries failed");
        // target/<profile>/deps/<test> -> target/debug (cargo build's profile).
        let exe = std::env::current_exe().expect("test executable");
        exe.ancestors().nth(3).expect("target dir").join("debug")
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

/// Runs `scripts/run-stack.sh` for `s` in `mode`, with `extra` flags, in a
/// fresh domain, writing the summary and trace to a scratch folder; then
/// checks that no process and no iceoryx2 file of the domain is left.
pub fn run_stack(s: &Scenario, mode: &str, extra: &[&str]) -> Finished {
    let _one = exclusive();
    let domain = unique_domain(mode);
    let dir = std::env::temp_dir().join(format!("stack-{domain}"));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let (summary, trace) = (dir.join("summary.json"), dir.join("trace.csv"));
    let initial = s.initial.iter().map(ToString::to_string).collect::<Vec<_>>().join(",");
    let output = Command::new("bash")
        .arg(root().join("scripts/run-stack.sh"))
        .args(["--plant", s.plant, "--controller", s.controller, "--mode", mode])
        .args(["--rate", &s.rate.to_string(), "--duration", &s.duration.to_string(), "--initial", &initial])
        .args(["--noise-power", &s.noise_power.to_string(), "--seed", &s.seed.to_string()])
        .args(["--domain", &domain])
        .arg("--summary")
        .arg(&summary)
        .arg("--trace")
        .arg(&trace)
        .args(extra)
        .env("PDP_BIN", bin_dir())
        .current_dir(root())
        .output()
        .expect("run-stack.sh");
    let finished = Finished {
        summary: std::fs::read_to_string(&summary).ok().map(|t| serde_json::from_str(&t).expect("summary JSON")),
        trace: std::fs::read_to_string(&trace).ok(),
        output,
        domain,
    };
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(left) = leftovers(&finished.domain) {
        panic!("{left}\nlauncher said:\n{}", finished.stderr());
    }
    finished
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
    let d = wire::bus::Domain::new(domain).expect("test domain");
    let files = wire::bus::cleanup::files_of(&d);
    if !files.is_empty() {
        return Err(format!("files of domain {domain} left: {files:?}"));
    }
    Ok(())
}

/// The processes whose command line has `--domain <domain>`.
pub fn processes_in(domain: &str) -> Vec<String> {
    let needle = format!("--domain\0{domain}\0");
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        if let Ok(cmdline) = std::fs::read(entry.path().join("cmdline"))
            && String::from_utf8_lossy(&cmdline).contains(&needle)
            && !String::from_utf8_lossy(&cmdline).contains("run-stack.sh")
        {
            found.push(String::from_utf8_lossy(&cmdline).replace('\0', " "));
        }
    }
    found
}
