//! Running a checked stack: the domain made clean first, the clock master
//! started and ready before the others, every exit observed as it happens
//! (a pidfd per child, the termination signals as a signalfd, one blocking
//! `poll`; nothing is polled on a timer), restarts after the plant's
//! watchdog had time to reach its safe state, an ordered stop, and the
//! domain's iceoryx2 files removed and checked gone on every path.
//!
//! Exit status: 0 if every process succeeded (or was restarted); otherwise
//! the first failing process's (a process killed by signal N counts as
//! 128 + N; 2 is bad input); 130 for an interrupted run that was otherwise
//! fine; 1 if the domain's files could not be removed. A recorder that dies
//! mid-run only costs the recording.

use std::collections::BTreeMap;
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use bus::{cleanup, nodes};
use wire::cli::Failure;
use wire::say;

use crate::check::Stack;
use crate::os;
pub use crate::os::Signals;
use crate::placement::Role;

/// How long each stage of a stop waits before the next: the plant first
/// (it writes its summary), then the relays, then the recorder (it flushes
/// its file); whatever is left after the last is killed.
const STOP_STAGES: [(&[Role], Duration); 3] = [
    (&[Role::Plant], Duration::from_secs(3)),
    (&[Role::Controller, Role::Noise, Role::Bridge], Duration::from_secs(3)),
    (&[Role::Recorder], Duration::from_secs(10)),
];

/// How long the others may take to end after the plant has.
const DRAIN: Duration = Duration::from_secs(10);

/// How long the clock master may take to join its domain.
const READY_TIMEOUT: Duration = Duration::from_secs(30);

/// A child and what the supervisor knows of it.
struct Slot {
    args: Vec<String>,
    child: Option<(Child, OwnedFd)>,
    /// Its exit status, once it ended for good.
    done: Option<i32>,
    restarts: u32,
    /// When a restart is due (the child has ended and waits for it).
    restart_at: Option<Instant>,
    /// The status it died with, while its restart is pending.
    died_with: i32,
}

/// The state of one run.
struct Supervisor<'a> {
    stack: &'a Stack,
    bin: PathBuf,
    slots: BTreeMap<Role, Slot>,
    status: i32,
    interrupted: bool,
    /// The stop under way: its stage and that stage's deadline.
    stop: Option<(usize, Instant)>,
    /// A stop to begin at this instant (after a peer's death).
    stop_at: Option<Instant>,
}

/// Runs `stack` with the programs in `bin`, SIGINT and SIGTERM read from
/// `signals` (taken before the stack was checked, so that a Ctrl-C at any
/// instant stops the run in order); returns the exit status.
pub fn run(stack: &Stack, bin: &Path, signals: &Signals) -> Result<i32, Failure> {
    for p in &stack.processes {
        let program = bin.join(p.role.program());
        if !program.is_file() {
            return Err(Failure::failed(format!(
                "{} not found (build the workspace: cargo build --release --workspace --bins, or set PDP_BIN)",
                program.display()
            )));
        }
    }
    make_domain_clean(stack)?;
    if let Some(sig) = signals.next() {
        say!("pdp-stack: {}: nothing started", signal_name(sig));
        return Ok(130);
    }
    let slots = stack
        .processes
        .iter()
        .map(|p| {
            (
                p.role,
                Slot { args: p.args.clone(), child: None, done: None, restarts: 0, restart_at: None, died_with: 0 },
            )
        })
        .collect();
    let mut s =
        Supervisor { stack, bin: bin.to_owned(), slots, status: 0, interrupted: false, stop: None, stop_at: None };
    s.start(signals)?;
    while s.slots.values().any(|slot| slot.done.is_none()) {
        s.step(signals)?;
    }
    let mut status = s.status;
    match cleanup::remove_leftovers(&stack.domain) {
        Ok(left) if left.is_empty() => {}
        Ok(left) => {
            say!("pdp-stack: domain {}: {} files remain: {left:?}", stack.domain.name(), left.len());
            status = if status == 0 { 1 } else { status };
        }
        Err(e) => {
            say!("pdp-stack: domain {}: {e}", stack.domain.name());
            status = if status == 0 { 1 } else { status };
        }
    }
    Ok(if s.interrupted && status == 0 { 130 } else { status })
}

/// Before a run: a domain where a stack's process runs is refused; what a
/// dead run left (a launcher killed with SIGKILL) is removed, and said so.
/// Other live members (a test's or a user's observer) are left alone, and
/// so are files too young to be a dead run's (the run's own clean-up at the
/// end removes them).
fn make_domain_clean(stack: &Stack) -> Result<(), Failure> {
    let domain = &stack.domain;
    let files = cleanup::files_of(domain);
    if files.is_empty() {
        return Ok(());
    }
    let members = nodes::members(domain).map_err(Failure::failed)?;
    let programs = [nodes::PLANT, nodes::NOISE, nodes::CONTROLLER, nodes::RECORDER, nodes::BRIDGE];
    let stack_member = |m: &&nodes::Member| m.alive && programs.contains(&m.name.as_str());
    let in_use: Vec<String> = members.iter().filter(stack_member).map(ToString::to_string).collect();
    if !in_use.is_empty() {
        return Err(Failure::input(format!(
            "domain {:?} is in use by {}: stop that run, or choose another domain (--set run.domain=NAME)",
            domain.name(),
            in_use.join(", ")
        )));
    }
    if members.iter().any(|m| m.alive) || !cleanup::settled(&files) {
        return Ok(()); // an observer's, or a joining process's
    }
    let found = files.len();
    let left = cleanup::remove_leftovers(domain).map_err(Failure::failed)?;
    if !left.is_empty() {
        return Err(Failure::failed(format!("domain {:?}: cannot remove {left:?}", domain.name())));
    }
    say!("pdp-stack: removed what an earlier run left in domain {:?} ({found} files)", domain.name());
    Ok(())
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGINT => "SIGINT",
        libc::SIGHUP => "SIGHUP",
        _ => "SIGTERM",
    }
}

/// The status a shell would report for `status`.
fn code_of(status: std::process::ExitStatus) -> i32 {
    status.code().unwrap_or_else(|| 128 + status.signal().unwrap_or(0))
}

impl Supervisor<'_> {
    fn spawn(&mut self, role: Role) -> Result<u32, Failure> {
        let slot = self.slots.get_mut(&role).expect("a planned role");
        let mut cmd = Command::new(self.bin.join(role.program()));
        cmd.args(&slot.args).stdin(Stdio::null());
        os::supervised(&mut cmd);
        let mut child = cmd.spawn().map_err(|e| Failure::failed(format!("cannot start {}: {e}", role.program())))?;
        let pid = child.id();
        let fd = os::pidfd(pid).map_err(|e| {
            // Untracked, it would outlive the run: end it now.
            let _ = (child.kill(), child.wait());
            Failure::failed(format!("pidfd of {}: {e}", role.program()))
        })?;
        slot.child = Some((child, fd));
        Ok(pid)
    }

    /// The process whose presence means the clock runs: plant-proc, or on
    /// the controller's host of a stack across two, the bridge.
    fn clock(&self) -> Role {
        self.stack.processes[0].role
    }

    /// The ordered start: the clock (the plant), then, once it has joined
    /// the domain, the others.
    fn start(&mut self, signals: &Signals) -> Result<(), Failure> {
        let clock = self.clock();
        self.spawn(clock)?;
        let since = Instant::now();
        // Start-up only: a bounded wait, 2 ms at a time, that also sees the
        // clock end and a Ctrl-C.
        while self.running(clock).is_some() && !nodes::is_alive(&self.stack.domain, clock.program()).unwrap_or(false) {
            if since.elapsed() > READY_TIMEOUT {
                say!(
                    "pdp-stack: {} did not join domain {:?} in {READY_TIMEOUT:?}",
                    clock.program(),
                    self.stack.domain.name()
                );
                self.begin_stop();
                break;
            }
            let fd = self.slots[&clock].child.as_ref().map(|(_, fd)| fd.as_fd()).expect("started");
            let ready = os::poll(&[signals.as_fd(), fd], Some(Duration::from_millis(2)))
                .map_err(|e| Failure::failed(format!("poll: {e}")))?;
            if ready[0] {
                while let Some(sig) = signals.next() {
                    self.on_signal(sig);
                }
                break;
            }
        }
        let mut started = vec![format!("{} {}", clock.name(), self.pid(clock))];
        if self.stop.is_none() && !self.interrupted && self.running(clock).is_some() {
            let others: Vec<Role> = self.stack.processes.iter().skip(1).map(|p| p.role).collect();
            for role in others {
                match self.spawn(role) {
                    Ok(pid) => started.push(format!("{} {pid}", role.name())),
                    Err(e) => {
                        // The clock runs: stop it in order rather than leave it.
                        say!("pdp-stack: {e}: stopping the set");
                        self.status = 1;
                        self.begin_stop();
                        break;
                    }
                }
            }
        }
        for slot in self.slots.values_mut().filter(|s| s.child.is_none() && s.restart_at.is_none()) {
            slot.done.get_or_insert(0); // never started: the plant ended first
        }
        say!("pdp-stack: domain {}: {}", self.stack.domain.name(), started.join(", "));
        Ok(())
    }

    fn pid(&self, role: Role) -> u32 {
        self.slots[&role].child.as_ref().map_or(0, |(c, _)| c.id())
    }

    /// The PID of `role` if it runs.
    fn running(&mut self, role: Role) -> Option<u32> {
        let slot = self.slots.get_mut(&role)?;
        let (child, _) = slot.child.as_mut()?;
        match child.try_wait() {
            Ok(None) => Some(child.id()),
            _ => None,
        }
    }

    /// One wait for the next event, and what follows from it.
    fn step(&mut self, signals: &Signals) -> Result<(), Failure> {
        let watched: Vec<Role> = self.slots.iter().filter(|(_, s)| s.child.is_some()).map(|(r, _)| *r).collect();
        let deadline = self.next_deadline();
        let ready = {
            let mut fds: Vec<BorrowedFd<'_>> = vec![signals.as_fd()];
            fds.extend(
                watched.iter().map(|r| self.slots[r].child.as_ref().map(|(_, fd)| fd.as_fd()).expect("watched")),
            );
            let timeout = deadline.map(|d| d.saturating_duration_since(Instant::now()));
            os::poll(&fds, timeout).map_err(|e| Failure::failed(format!("poll: {e}")))?
        };
        if ready[0] {
            while let Some(sig) = signals.next() {
                self.on_signal(sig);
            }
        }
        for (role, _) in watched.iter().zip(&ready[1..]).filter(|(_, r)| **r) {
            let slot = self.slots.get_mut(role).expect("watched");
            let (child, _) = slot.child.as_mut().expect("watched");
            // Its pidfd is readable: it has ended. A status that cannot be
            // read (reaped by someone else) counts as a failure.
            let code = match child.try_wait() {
                Ok(Some(status)) => code_of(status),
                Ok(None) => continue,
                Err(e) => {
                    say!("pdp-stack: {}: its exit status is lost ({e}): counted as 1", role.program());
                    1
                }
            };
            slot.child = None;
            self.on_exit(*role, code);
        }
        self.on_time()
    }

    fn next_deadline(&self) -> Option<Instant> {
        let restarts = self.slots.values().filter_map(|s| s.restart_at);
        restarts.chain(self.stop_at).chain(self.stop.map(|(_, d)| d)).min()
    }

    fn on_signal(&mut self, sig: i32) {
        if self.interrupted {
            say!("pdp-stack: interrupted again: killing the set");
            for slot in self.slots.values() {
                if let Some((_, fd)) = &slot.child {
                    os::signal(fd, libc::SIGKILL);
                }
            }
            return;
        }
        say!("pdp-stack: {}: stopping the set (plant, relays, recorder)", signal_name(sig));
        self.interrupted = true;
        self.begin_stop();
    }

    /// Whether `role`, just ended with `code`, is to be started again.
    fn restart_due(&mut self, role: Role, code: i32) -> bool {
        let s = &self.stack.file.stack.supervision;
        let listed = s.restart.iter().any(|n| n == role.name());
        let slot = &self.slots[&role];
        code != 0
            && code != 2
            && self.stop.is_none()
            && self.stop_at.is_none()
            && !self.interrupted
            && listed
            && slot.restarts < s.max_restarts
            && self.running(self.clock()).is_some()
    }

    fn on_exit(&mut self, role: Role, code: i32) {
        if self.restart_due(role, code) {
            let slot = self.slots.get_mut(&role).expect("planned");
            slot.restarts += 1;
            slot.died_with = code;
            // The plant reaches its safe state first.
            slot.restart_at = Some(Instant::now() + self.stack.grace());
            say!("pdp-stack: {} ended with status {code}: restarting it in {:?}", role.name(), self.stack.grace());
            return;
        }
        self.slots.get_mut(&role).expect("planned").done = Some(code);
        let joined = || nodes::members(&self.stack.domain).is_ok_and(|m| m.iter().any(|m| m.name == nodes::RECORDER));
        if self.interrupted {
            // Stopped by the launcher (a plant still starting says so with 1).
        } else if role == Role::Recorder && code != 0 && code != 2 && joined() {
            say!("pdp-stack: the recorder ended with status {code}: the run goes on unrecorded");
        } else if code != 0 && self.status == 0 {
            self.status = code;
            say!("pdp-stack: {} failed (status {code}): stopping the set", role.name());
            if role == self.clock() || self.stop.is_some() {
                self.begin_stop();
            } else {
                // A dead peer: the plant's watchdog reaches its safe state first.
                self.stop_at.get_or_insert(Instant::now() + self.stack.grace());
            }
        }
        if role == self.clock() {
            // Nothing to restart into a run that has ended; the others end
            // after the last sample (or their silence limit), else are stopped.
            self.cancel_restarts();
            self.stop_at.get_or_insert(Instant::now() + DRAIN);
        }
        self.advance_stop();
    }

    fn on_time(&mut self) -> Result<(), Failure> {
        let now = Instant::now();
        if self.stop_at.is_some_and(|t| t <= now) {
            self.stop_at = None;
            self.begin_stop();
        }
        let due: Vec<Role> =
            self.slots.iter().filter(|(_, s)| s.restart_at.is_some_and(|t| t <= now)).map(|(r, _)| *r).collect();
        if !due.is_empty() && (self.stop_at.is_some() || self.running(self.clock()).is_none()) {
            // A stop is due, or the run has ended: nothing to restart into.
            self.cancel_restarts();
        }
        for role in due {
            if self.slots[&role].restart_at.is_none() {
                continue; // cancelled just now
            }
            let pid = match self.spawn(role) {
                Ok(pid) => pid,
                Err(e) => {
                    // The set is running: stop it in order rather than leave it.
                    say!("pdp-stack: {e}: stopping the set");
                    self.slots.get_mut(&role).expect("planned").restart_at = None;
                    self.slots.get_mut(&role).expect("planned").done = Some(1);
                    self.status = if self.status == 0 { 1 } else { self.status };
                    self.begin_stop();
                    continue;
                }
            };
            self.slots.get_mut(&role).expect("planned").restart_at = None;
            let slot = &self.slots[&role];
            say!(
                "pdp-stack: {}: restarted it with the same arguments as pid {pid} ({} of {})",
                role.name(),
                slot.restarts,
                self.stack.file.stack.supervision.max_restarts
            );
        }
        if let Some((stage, deadline)) = self.stop
            && deadline <= now
        {
            if stage + 1 < STOP_STAGES.len() {
                self.enter_stage(stage + 1);
            } else {
                for (role, slot) in &self.slots {
                    if let Some((_, fd)) = &slot.child {
                        say!("pdp-stack: {} did not stop in time: killed it", role.program());
                        os::signal(fd, libc::SIGKILL);
                    }
                }
                self.stop = Some((stage, now + Duration::from_secs(5)));
            }
        }
        self.advance_stop();
        Ok(())
    }

    /// A process whose restart was pending when the run ended or stopped
    /// ends with the status it died with.
    fn cancel_restarts(&mut self) {
        for (role, slot) in self.slots.iter_mut().filter(|(_, s)| s.restart_at.is_some()) {
            slot.restart_at = None;
            let code = slot.died_with;
            slot.done = Some(code);
            if !self.interrupted && self.status == 0 {
                say!("pdp-stack: {} ended with status {code} and was not restarted: the run ended first", role.name());
                self.status = code;
            }
        }
    }

    fn begin_stop(&mut self) {
        self.stop_at = None;
        self.cancel_restarts();
        if self.stop.is_none() {
            self.enter_stage(0);
            self.advance_stop();
        }
    }

    fn enter_stage(&mut self, stage: usize) {
        let (roles, wait) = STOP_STAGES[stage];
        for role in roles {
            if let Some(Slot { child: Some((_, fd)), .. }) = self.slots.get(role) {
                os::signal(fd, libc::SIGTERM);
            }
        }
        self.stop = Some((stage, Instant::now() + wait));
    }

    /// Moves a stop on as soon as its stage's processes have all ended.
    fn advance_stop(&mut self) {
        while let Some((stage, _)) = self.stop {
            let (roles, _) = STOP_STAGES[stage];
            let left = roles.iter().any(|r| self.slots.get(r).is_some_and(|s| s.child.is_some()));
            if left || stage + 1 >= STOP_STAGES.len() {
                return;
            }
            self.enter_stage(stage + 1);
        }
    }
}
