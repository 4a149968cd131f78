//! The operating system's floor under a wake-up: words in an anonymous
//! shared mapping that one process sets and another sleeps on with a futex
//! (`futex(2)`: `FUTEX_WAIT` while the word still holds the value the
//! sleeper last saw, `FUTEX_WAKE` after a store), and `fork` to share the
//! mapping with child processes. No iceoryx2, no busy-waiting. Used by
//! `raw-chain floor`, the benchmark of what waking three processes in turn
//! costs without any middleware; with [`super::os`], the only module that
//! calls libc.
#![allow(unsafe_code)]

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::Duration;

/// Sleeps on `word` while it holds `expected`, for at most `timeout`
/// (relative; `None`: no limit): one `FUTEX_WAIT`, on a word of shared
/// memory or not. `Err` holds the call's error number: `EAGAIN` (the word
/// had moved), `ETIMEDOUT` or `EINTR` (a signal).
pub fn wait_while(word: &AtomicU32, expected: u32, timeout: Option<Duration>) -> Result<(), i32> {
    let ts = timeout.map(|t| libc::timespec { tv_sec: t.as_secs() as libc::time_t, tv_nsec: t.subsec_nanos() as _ });
    let ts = ts.as_ref().map_or(std::ptr::null(), |t| t as *const libc::timespec);
    // SAFETY: FUTEX_WAIT on a live atomic word with a valid (or null)
    // relative timeout; it returns at once if the word no longer holds
    // `expected`, and writes no memory.
    let rc = unsafe { libc::syscall(libc::SYS_futex, word.as_ptr(), libc::FUTEX_WAIT, expected, ts, 0, 0) };
    if rc == -1 { Err(std::io::Error::last_os_error().raw_os_error().unwrap_or(0)) } else { Ok(()) }
}

/// Wakes up to `sleepers` processes asleep on `word`: one `FUTEX_WAKE`.
pub fn wake(word: &AtomicU32, sleepers: i32) {
    // SAFETY: FUTEX_WAKE on a live atomic word; no memory is written.
    unsafe { libc::syscall(libc::SYS_futex, word.as_ptr(), libc::FUTEX_WAKE, sleepers, 0, 0, 0) };
}

/// A futex word and the payload and stamp that go with it, one per hop.
#[repr(C)]
pub struct Hop {
    /// The number of the last message put on the hop (0: none yet).
    pub sequence: AtomicU32,
    /// When the producer stored it (monotonic ns).
    pub stamp_ns: AtomicU64,
    /// The message's bytes, copied by the producer before the store.
    pub payload: [AtomicU64; PAYLOAD_WORDS],
}

/// The words a hop can carry: a state sample of up to 64 coordinates (the
/// floor's hops carry the raw chain's messages, of the cart's size).
pub const PAYLOAD_WORDS: usize = crate::message::state_bytes(64).div_ceil(8);

/// `hops` hops in memory shared with the children of [`fork`].
pub struct SharedHops {
    base: *mut Hop,
    hops: usize,
}

impl SharedHops {
    /// An anonymous shared mapping of `hops` zeroed hops.
    pub fn new(hops: usize) -> std::io::Result<Self> {
        let len = hops * std::mem::size_of::<Hop>();
        // SAFETY: a fresh anonymous mapping; zeroed memory is a valid Hop
        // (atomics of zero).
        let base = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        if base == libc::MAP_FAILED {
            return Err(std::io::Error::last_os_error());
        }
        Ok(Self { base: base.cast(), hops })
    }

    /// Hop `i`.
    pub fn hop(&self, i: usize) -> &Hop {
        assert!(i < self.hops, "hop {i} of {}", self.hops);
        // SAFETY: in the mapping, which lives as long as self; Hop is all
        // atomics, so shared references across processes are sound.
        unsafe { &*self.base.add(i) }
    }
}

impl Drop for SharedHops {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `new`, unmapped once.
        unsafe { libc::munmap(self.base.cast(), self.hops * std::mem::size_of::<Hop>()) };
    }
}

impl Hop {
    /// Puts message `sequence` with `payload` on the hop and wakes its
    /// sleeper; returns the store's stamp.
    pub fn put(&self, sequence: u32, payload: &[u64]) -> u64 {
        let now = self.store(sequence, payload);
        self.wake();
        now
    }

    /// The first half of [`Self::put`]: stores the message and its stamp
    /// (nobody is woken yet); returns the stamp.
    pub fn store(&self, sequence: u32, payload: &[u64]) -> u64 {
        for (slot, v) in self.payload.iter().zip(payload) {
            slot.store(*v, Ordering::Relaxed);
        }
        let now = super::os::monotonic_ns();
        self.stamp_ns.store(now, Ordering::Relaxed);
        self.sequence.store(sequence, Ordering::Release);
        now
    }

    /// The second half of [`Self::put`]: wakes the sleeper.
    pub fn wake(&self) {
        wake(&self.sequence, 1);
    }

    /// Sleeps until the hop holds a message other than `seen`, or `timeout`
    /// passes; returns the sequence it holds then.
    pub fn wait_past(&self, seen: u32, timeout: Duration) -> u32 {
        let deadline = super::os::monotonic_ns() + timeout.as_nanos() as u64;
        loop {
            let now = self.sequence.load(Ordering::Acquire);
            let clock = super::os::monotonic_ns();
            if now != seen || clock >= deadline {
                return now;
            }
            // A timeout, a signal or a moved word: the loop looks again.
            let _ = wait_while(&self.sequence, seen, Some(Duration::from_nanos(deadline - clock)));
        }
    }

    /// The last message's number and stamp.
    pub fn latest(&self) -> (u32, u64) {
        let sequence = self.sequence.load(Ordering::Acquire);
        (sequence, self.stamp_ns.load(Ordering::Relaxed))
    }

    /// The payload's first `out.len()` words.
    pub fn read(&self, out: &mut [u64]) {
        for (o, slot) in out.iter_mut().zip(&self.payload) {
            *o = slot.load(Ordering::Relaxed);
        }
    }
}

/// Runs `child` in a forked child process, which exits with its status;
/// returns the child's PID. Call it before any thread is started.
pub fn fork(child: impl FnOnce() -> i32) -> std::io::Result<libc::pid_t> {
    // SAFETY: the caller is single-threaded (documented); the child runs
    // `child` and leaves by `_exit`, never returning into the parent's code.
    match unsafe { libc::fork() } {
        -1 => Err(std::io::Error::last_os_error()),
        0 => {
            let status = child();
            // SAFETY: ends the child without running the parent's exit hooks.
            unsafe { libc::_exit(status) }
        }
        pid => Ok(pid),
    }
}

/// Waits for child `pid` to end; its exit status, or `None` if it did not
/// end normally.
pub fn wait_child(pid: libc::pid_t) -> Option<i32> {
    let mut status = 0;
    // SAFETY: waits for our own child.
    let rc = unsafe { libc::waitpid(pid, &mut status, 0) };
    (rc == pid && libc::WIFEXITED(status)).then(|| libc::WEXITSTATUS(status))
}
