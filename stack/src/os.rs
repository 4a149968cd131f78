//! The few Linux calls the supervisor needs: termination signals as a file
//! descriptor (`signalfd`), a child's exit as one (`pidfd_open`), one
//! blocking `poll` over both, signals to children, and children that end
//! with the launcher (`PR_SET_PDEATHSIG`, for a launcher killed with
//! SIGKILL).
#![allow(unsafe_code)]

use std::io;
use std::os::fd::{AsFd, AsRawFd, BorrowedFd, FromRawFd, OwnedFd};
use std::os::unix::process::CommandExt;
use std::process::Command;
use std::time::Duration;

/// SIGINT, SIGTERM and SIGHUP (a closed terminal), blocked for the
/// launcher's own thread and read from
/// a descriptor instead (its children unblock them: [`supervised`]).
#[derive(Debug)]
pub struct Signals {
    fd: OwnedFd,
}

impl Signals {
    /// Blocks the three and opens their descriptor; makes SIGCHLD
    /// the default again (a parent that ignored it would have the kernel
    /// reap the children before the launcher reads their status).
    pub fn take() -> io::Result<Self> {
        // SAFETY: the set is initialised by sigemptyset before use; the
        // calls only read it; SIG_DFL is a valid disposition for SIGCHLD.
        unsafe {
            libc::signal(libc::SIGCHLD, libc::SIG_DFL);
            let set = termination_set();
            if libc::pthread_sigmask(libc::SIG_BLOCK, &raw const set, std::ptr::null_mut()) != 0 {
                return Err(io::Error::last_os_error());
            }
            let fd = libc::signalfd(-1, &raw const set, libc::SFD_CLOEXEC | libc::SFD_NONBLOCK);
            if fd < 0 {
                return Err(io::Error::last_os_error());
            }
            Ok(Self { fd: OwnedFd::from_raw_fd(fd) })
        }
    }

    /// The next pending signal's number, if one is pending.
    pub fn next(&self) -> Option<i32> {
        // SAFETY: reads at most one signalfd_siginfo into a buffer of its
        // size.
        unsafe {
            let mut info: libc::signalfd_siginfo = std::mem::zeroed();
            let size = std::mem::size_of::<libc::signalfd_siginfo>();
            let n = libc::read(self.fd.as_raw_fd(), (&raw mut info).cast(), size);
            (n == size as isize).then_some(info.ssi_signo as i32)
        }
    }
}

/// The set {SIGINT, SIGTERM, SIGHUP}.
fn termination_set() -> libc::sigset_t {
    // SAFETY: sigemptyset initialises the set before sigaddset reads it.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&raw mut set);
        libc::sigaddset(&raw mut set, libc::SIGINT);
        libc::sigaddset(&raw mut set, libc::SIGTERM);
        libc::sigaddset(&raw mut set, libc::SIGHUP);
        set
    }
}

impl AsFd for Signals {
    fn as_fd(&self) -> BorrowedFd<'_> {
        self.fd.as_fd()
    }
}

/// A descriptor that becomes readable when process `pid` ends.
pub fn pidfd(pid: u32) -> io::Result<OwnedFd> {
    // SAFETY: pidfd_open takes a pid and flags and returns a new descriptor.
    let fd = unsafe { libc::syscall(libc::SYS_pidfd_open, pid as libc::pid_t, 0) };
    if fd < 0 {
        return Err(io::Error::last_os_error());
    }
    // SAFETY: a fresh descriptor that nothing else owns.
    Ok(unsafe { OwnedFd::from_raw_fd(fd as i32) })
}

/// Blocks until one of `fds` is readable or `timeout` passes (`None`:
/// forever); returns which are readable. Interrupted calls return none.
pub fn poll(fds: &[BorrowedFd<'_>], timeout: Option<Duration>) -> io::Result<Vec<bool>> {
    let mut polled: Vec<libc::pollfd> =
        fds.iter().map(|fd| libc::pollfd { fd: fd.as_raw_fd(), events: libc::POLLIN, revents: 0 }).collect();
    let ms = timeout.map_or(-1, |t| i32::try_from(t.as_millis().max(1)).unwrap_or(i32::MAX));
    // SAFETY: `polled` holds `fds.len()` initialised entries.
    let n = unsafe { libc::poll(polled.as_mut_ptr(), polled.len() as libc::nfds_t, ms) };
    if n < 0 {
        let e = io::Error::last_os_error();
        return if e.kind() == io::ErrorKind::Interrupted { Ok(vec![false; fds.len()]) } else { Err(e) };
    }
    Ok(polled.iter().map(|p| p.revents != 0).collect())
}

/// Sends `signal` to the process of `pidfd` (an ended one is not an
/// error). Through the pidfd, never a PID: a PID is reused once its
/// process is reaped, a pidfd never names another process.
pub fn signal(pidfd: &OwnedFd, signal: i32) {
    let null = std::ptr::null::<libc::siginfo_t>();
    // SAFETY: pidfd_send_signal takes a pidfd, a signal number, no siginfo
    // and no flags.
    unsafe { libc::syscall(libc::SYS_pidfd_send_signal, pidfd.as_raw_fd(), signal, null, 0) };
}

/// Makes `cmd`'s process a group of its own (a terminal's Ctrl-C reaches
/// the launcher only, which stops the set in order) that receives SIGTERM
/// when the launcher dies, even by SIGKILL, with those three signals
/// unblocked (the mask is inherited across `exec`).
pub fn supervised(cmd: &mut Command) {
    let launcher = std::process::id() as libc::pid_t;
    let set = termination_set();
    cmd.process_group(0);
    // SAFETY: the closure runs between fork and exec and makes only
    // async-signal-safe calls (sigprocmask, prctl, getppid).
    unsafe {
        cmd.pre_exec(move || {
            if libc::sigprocmask(libc::SIG_UNBLOCK, &raw const set, std::ptr::null_mut()) != 0 {
                return Err(io::Error::last_os_error());
            }
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong, 0, 0, 0) != 0 {
                return Err(io::Error::last_os_error());
            }
            // The launcher may have died before the prctl: then nobody would
            // signal this process.
            if libc::getppid() != launcher {
                return Err(io::Error::from_raw_os_error(libc::ESRCH)); // no allocation here
            }
            Ok(())
        });
    }
}
