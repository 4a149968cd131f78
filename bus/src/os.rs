//! The operating-system calls of the stack, in one place: the monotonic clock,
//! absolute-deadline sleeping, timer slack, real-time scheduling, memory
//! locking, termination signals, resource usage.
#![allow(unsafe_code)]

use std::sync::atomic::{AtomicBool, Ordering};

/// The bytes free to this user in the file system of `dir` (`/dev/shm`
/// for iceoryx2's segments), if it can be asked.
pub fn free_bytes(dir: &str) -> Option<u64> {
    let path = std::ffi::CString::new(dir).ok()?;
    // SAFETY: all-zero bytes are a valid statvfs, which the call fills in.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `path` is NUL-terminated and `st` is writable.
    let rc = unsafe { libc::statvfs(path.as_ptr(), &mut st) };
    (rc == 0).then(|| st.f_bavail as u64 * st.f_frsize as u64)
}

/// `CLOCK_MONOTONIC` now, ns: the time base of every hop timestamp (shared by
/// all processes of the machine).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until `CLOCK_MONOTONIC` reaches `deadline_ns` (absolute, so the
/// work time and the wake latency of one tick do not drift the next). Returns
/// early (false) if a signal interrupts it.
pub fn sleep_until_ns(deadline_ns: u64) -> bool {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: `ts` is a valid timespec; the remainder pointer may be null with TIMER_ABSTIME.
    let rc = unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) };
    rc == 0
}

/// A span of `CLOCK_MONOTONIC` that is a whole number of the kernel's
/// scheduler ticks for every `CONFIG_HZ` Linux offers (100, 250, 300,
/// 1000): the kernel aligns its periodic tick to multiples of its tick
/// period in that clock (`/proc/timer_list` shows `tick_nohz_handler`
/// expiring on them; `skew_tick=1` shifts the other CPUs', not CPU 0's).
pub const KERNEL_TICK_GRID_NS: u64 = 20_000_000;

/// The first deadline of a clock of period `period_ns` started at
/// `now_ns`: at least a period away, half a period after a multiple of
/// [`KERNEL_TICK_GRID_NS`]. Every deadline `first + k * period` is then
/// at least half a period from the kernel's tick whenever the period
/// divides the tick's (1, 2, 5, 10 kHz against 250 Hz): the tick fires
/// mid-way between two deadlines, after the loop's hops have run. At a
/// random phase it could land inside every fourth 1 kHz tick's hops, and
/// then every chain's p99 rose, the floor's too (docs/latency.md, "The
/// kernel's tick").
pub fn first_deadline_ns(now_ns: u64, period_ns: u64) -> u64 {
    (now_ns + period_ns).div_ceil(KERNEL_TICK_GRID_NS) * KERNEL_TICK_GRID_NS + period_ns / 2
}

/// Sleeps until `deadline_ns` as [`sleep_until_ns`] does, through any
/// interruption, unless SIGINT or SIGTERM arrived (before the sleep or
/// during it): then returns false at once. A pacing loop calls it every
/// tick, so a signal that lands during a tick's work is seen too.
pub fn pace_until_ns(deadline_ns: u64) -> bool {
    loop {
        if termination_requested() {
            return false;
        }
        if sleep_until_ns(deadline_ns) {
            return true;
        }
    }
}

/// Sleeps until `port`'s descriptor has something to read or `timeout`
/// passes (`ppoll(2)`, no polling loop); returns whether it has. A signal
/// ends the wait early (false); an error on the descriptor ends it too
/// (true: the read that follows reports it).
pub fn wait_readable(port: &impl iceoryx2::prelude::FileDescriptorBased, timeout: std::time::Duration) -> bool {
    // SAFETY: the descriptor is only polled, never closed or handed on; `port` keeps it open.
    let fd = unsafe { port.file_descriptor().native_handle() };
    let mut pollfd = libc::pollfd { fd, events: libc::POLLIN, revents: 0 };
    let ts = libc::timespec {
        tv_sec: timeout.as_secs() as libc::time_t,
        tv_nsec: libc::c_long::from(timeout.subsec_nanos()),
    };
    // SAFETY: one valid pollfd and a valid timespec; a null signal mask keeps this thread's mask.
    unsafe { libc::ppoll(&mut pollfd, 1, &ts, std::ptr::null()) > 0 }
}

/// The CPUs this process may run on (`sched_getaffinity(2)`), ascending.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: a zeroed cpu_set_t is an empty set; the call writes at most its size.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let ok = unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } == 0;
    let cpus = if ok { 0..libc::CPU_SETSIZE as usize } else { 0..0 };
    // SAFETY: every index is below CPU_SETSIZE.
    cpus.filter(|&cpu| unsafe { libc::CPU_ISSET(cpu, &set) }).collect()
}

/// Pins this process to `cpus` (`sched_setaffinity(2)`); the error names
/// the reason.
pub fn pin_to_cpus(cpus: &[usize]) -> Result<(), String> {
    // SAFETY: as in allowed_cpus; CPU_SET is given indices below CPU_SETSIZE only.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for &cpu in cpus.iter().filter(|&&cpu| cpu < libc::CPU_SETSIZE as usize) {
        unsafe { libc::CPU_SET(cpu, &mut set) };
    }
    // SAFETY: a valid set of its own size.
    if unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// Sets this thread's timer slack to 1 ns (the default, 50 us, would make
/// every 1 kHz wake-up about 50 us late). Returns whether it took.
pub fn minimize_timer_slack() -> bool {
    // SAFETY: PR_SET_TIMERSLACK takes one unsigned long argument; no memory is passed.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) == 0 }
}

/// The shortest and longest slice the kernel lets a task ask for, in µs
/// (EEVDF clamps `sched_runtime` to 0.1 to 100 ms).
pub const SLICE_US: (u64, u64) = (100, 100_000);

/// `struct sched_attr` of sched_setattr(2).
#[repr(C)]
#[derive(Default)]
struct SchedAttr {
    size: u32,
    policy: u32,
    flags: u64,
    nice: i32,
    priority: u32,
    runtime_ns: u64,
    deadline_ns: u64,
    period_ns: u64,
    util_min: u32,
    util_max: u32,
}

/// Asks the kernel to give this thread (and the threads it starts) a time
/// slice of `us` µs under its normal policy. Under EEVDF (Linux 6.12 on) a
/// woken task whose slice is shorter than the running task's preempts it
/// at once, so a process woken by the one before it in the loop runs
/// before that one finishes its tick. Returns the slice the kernel
/// reports afterwards, in µs: an older kernel accepts the call and keeps
/// its own slice (the caller tells the user). `us` must lie in
/// [`SLICE_US`]; no privilege is needed.
pub fn request_slice(us: u64) -> Result<u64, String> {
    let size = size_of::<SchedAttr>() as u32;
    let mut attr = SchedAttr { size, policy: libc::SCHED_OTHER as u32, runtime_ns: us * 1000, ..SchedAttr::default() };
    // SAFETY: pid 0 is this thread; `attr` is a valid sched_attr of `size` bytes.
    if unsafe { libc::syscall(libc::SYS_sched_setattr, 0, &attr, 0) } != 0 {
        return Err(std::io::Error::last_os_error().to_string());
    }
    attr = SchedAttr::default();
    // SAFETY: as above; the kernel writes at most `size` bytes into `attr`.
    if unsafe { libc::syscall(libc::SYS_sched_getattr, 0, &mut attr, size, 0) } != 0 {
        return Err(std::io::Error::last_os_error().to_string());
    }
    Ok(attr.runtime_ns / 1000)
}

/// What `--rt` obtained.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RealtimeReport {
    /// `SCHED_FIFO` was granted (else the error).
    pub fifo: Result<i32, String>,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)` was granted (else the error).
    pub locked: Result<(), String>,
}

/// Tries `SCHED_FIFO` at `priority` and `mlockall`; either may be refused
/// (no CAP_SYS_NICE, RLIMIT_MEMLOCK), which is reported, not fatal.
pub fn try_realtime(priority: i32) -> RealtimeReport {
    let param = libc::sched_param { sched_priority: priority };
    // SAFETY: pid 0 is this thread; `param` is a valid sched_param.
    let fifo = if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
        Ok(priority)
    } else {
        Err(std::io::Error::last_os_error().to_string())
    };
    // SAFETY: mlockall takes flags only.
    let locked = if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    };
    RealtimeReport { fifo, locked }
}

static TERMINATION: AtomicBool = AtomicBool::new(false);

extern "C" fn on_termination(_: libc::c_int) {
    TERMINATION.store(true, Ordering::SeqCst);
}

/// Installs SIGINT and SIGTERM handlers that only set a flag (without
/// `SA_RESTART`, so a blocking wait returns and the loop sees the flag).
pub fn catch_termination() {
    // SAFETY: the handler only stores to an atomic (async-signal-safe); the
    // sigaction struct is zero-initialised and then filled in.
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = on_termination as extern "C" fn(libc::c_int) as usize;
        libc::sigemptyset(&mut action.sa_mask);
        for signal in [libc::SIGINT, libc::SIGTERM] {
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

/// Whether SIGINT or SIGTERM arrived since [`catch_termination`].
pub fn termination_requested() -> bool {
    TERMINATION.load(Ordering::SeqCst)
}

/// This process's resource usage so far.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Usage {
    /// User plus system CPU time, s.
    pub cpu_s: f64,
    /// Page faults that needed I/O.
    pub major_faults: u64,
    /// Minor page faults.
    pub minor_faults: u64,
    /// Voluntary context switches (blocking waits).
    pub voluntary_switches: u64,
    /// Involuntary context switches (preemptions).
    pub involuntary_switches: u64,
}

/// `getrusage(RUSAGE_SELF)`.
pub fn usage() -> Usage {
    // SAFETY: `ru` is a valid, writable rusage.
    let ru = unsafe {
        let mut ru: libc::rusage = std::mem::zeroed();
        libc::getrusage(libc::RUSAGE_SELF, &mut ru);
        ru
    };
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Usage {
        cpu_s: secs(ru.ru_utime) + secs(ru.ru_stime),
        major_faults: ru.ru_majflt as u64,
        minor_faults: ru.ru_minflt as u64,
        voluntary_switches: ru.ru_nvcsw as u64,
        involuntary_switches: ru.ru_nivcsw as u64,
    }
}

#[cfg(test)]
mod tests {
    /// The distance from `t` to the nearest tick of a kernel at `hz`.
    fn from_tick(t: u64, hz: u64) -> u64 {
        let tick = 1_000_000_000 / hz;
        (t % tick).min(tick - t % tick)
    }

    /// Oracle: every deadline of the first few seconds, against every
    /// tick of kernels at 100, 250 and 1000 Hz, checked one by one.
    #[test]
    fn deadlines_keep_half_a_period_from_the_kernels_tick() {
        for rate in [1000u64, 2000, 5000, 10_000] {
            let period = 1_000_000_000 / rate;
            for now in [0, 1, 3_999_999, 86_487_421_234_567] {
                let first = super::first_deadline_ns(now, period);
                assert!(
                    first >= now + period && first < now + period + super::KERNEL_TICK_GRID_NS + period,
                    "{rate} Hz"
                );
                for k in 0..3 * rate {
                    for hz in [100, 250, 1000] {
                        let away = from_tick(first + k * period, hz);
                        assert!(away >= period / 2, "{rate} Hz, tick {k}, HZ {hz}: {away} ns from the kernel's tick");
                    }
                }
            }
        }
    }

    /// At 300 Hz (a tick of 3.33 ms, which 1 ms does not divide) a 1 kHz
    /// deadline still keeps a sixth of a millisecond from the tick.
    #[test]
    fn a_300_hz_tick_stays_a_sixth_of_a_period_away() {
        let first = super::first_deadline_ns(5, 1_000_000);
        let nearest = (0..3000).map(|k| from_tick(first + k * 1_000_000, 300)).min().expect("ticks");
        assert!((166_000..=166_667).contains(&nearest), "{nearest} ns");
    }

    /// The kernel's own account of a thread's slice (`se.slice` in
    /// /proc/thread-self/sched, in ns) is what [`super::request_slice`]
    /// asked for and reported (Linux 6.12 on, as on this machine).
    #[test]
    fn a_requested_slice_is_the_threads_slice() {
        let (got, slice) = std::thread::spawn(|| {
            let got = super::request_slice(300).expect("sched_setattr");
            let sched = std::fs::read_to_string("/proc/thread-self/sched").expect("/proc/thread-self/sched");
            let line = sched.lines().find(|l| l.starts_with("se.slice")).expect("se.slice").to_owned();
            (got, line.rsplit(' ').next().and_then(|v| v.parse::<u64>().ok()).expect(&line))
        })
        .join()
        .expect("thread");
        assert_eq!((got, slice), (300, 300_000));
    }
}
