//! The loop's hop at the operating system's floor: a control topic's newest
//! message in a shared segment of its writer's own, beside one futex word
//! that its readers sleep on ([`crate::WakePath::Lane`]).
//!
//! A hop through the board and iceoryx2's event ports runs about three
//! times the floor's instructions on four times its code pages
//! (docs/latency.md, "The code a relay runs"), all of it fetched again on
//! caches gone cold between two ticks. A lane is the floor's hop
//! ([`super::futex`]) with what the stack needs around it: the writer
//! copies the message into its slot under a sequence lock, counts it on
//! the word and wakes every sleeper with one `FUTEX_WAKE`; a reader with
//! nothing new sleeps with one `FUTEX_WAIT` while the word does not move,
//! then copies the slot out. No iceoryx2 code runs on the hop.
//!
//! iceoryx2 keeps the rest: the writer is found among the topic's live
//! publishers, and its lane by its node's name; a reader not yet on a lane
//! sleeps on the topic's event listener, which the outlet notifies while
//! the topic has more listeners than the lane has readers (a reader that
//! came before the writer, or the reader of a restarted writer's
//! predecessor). A writer that ends closes its lane and wakes its readers;
//! one that was killed leaves its segment until a process of the domain
//! joins or ends (`remove_orphans`) or the domain is cleaned up
//! ([`super::cleanup`]), which find it by the domain's prefix.
#![allow(unsafe_code)]

use std::cell::{Cell, RefCell};
use std::ffi::CString;
use std::marker::PhantomData;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering, fence};
use std::time::Duration;

use iceoryx2::identifiers::UniqueNodeId;

use super::board::Read;
use super::message::{Header, Message};
use super::{BusError, Domain};

/// The segment's fixed part, before the header and the values.
#[repr(C)]
struct Control {
    /// Set last by the writer, once the rest is: the segment is a lane.
    magic: AtomicU64,
    /// The values the slot holds.
    capacity: AtomicU64,
    /// The futex word: bumped after every message, and when the writer
    /// ends (readers sleep on it while no new message is there).
    written: AtomicU32,
    /// 1 once the writer has ended.
    closed: AtomicU32,
    /// Readers that opened the lane and have not dropped it (a killed
    /// reader's stays counted: its successor is then found by its own
    /// search, not woken into it).
    attached: AtomicU32,
    _pad: u32,
    /// The sequence lock: odd while the slot is being written.
    version: AtomicU64,
    /// Messages written (the one in the slot is number `count`).
    count: AtomicU64,
    /// The values of the one in the slot.
    len: AtomicU64,
}

const MAGIC: u64 = u64::from_le_bytes(*b"pdp-lane");
/// Where the header starts (a cache line after the control block's start).
const HEADER_AT: usize = 64;

const _: () = assert!(size_of::<Control>() <= HEADER_AT);

fn values_at<H>() -> usize {
    HEADER_AT + size_of::<H>().next_multiple_of(align_of::<f64>())
}

fn segment_bytes<H>(capacity: usize) -> usize {
    values_at::<H>() + capacity.max(1) * size_of::<f64>()
}

/// The segment's name: the domain's prefix (so its clean-up finds it), the
/// topic and the writer's node.
fn name(domain: &Domain, topic: &str, writer: &UniqueNodeId) -> String {
    format!("/{}{}.lane.{writer}", domain.prefix(), topic.replace('/', "."))
}

/// A mapped segment.
struct Mapping {
    base: NonNull<u8>,
    bytes: usize,
}

impl Mapping {
    /// Maps the shared memory object `name`: created (`bytes` long, zeroed)
    /// if `create`, else opened as it is.
    fn new(name: &str, create: Option<usize>) -> std::io::Result<Self> {
        let c_name = CString::new(name).map_err(std::io::Error::other)?;
        let flags = if create.is_some() { libc::O_CREAT | libc::O_EXCL | libc::O_RDWR } else { libc::O_RDWR };
        // SAFETY: a NUL-terminated name; the descriptor is closed below.
        let fd = unsafe { libc::shm_open(c_name.as_ptr(), flags, 0o600) };
        if fd < 0 {
            return Err(std::io::Error::last_os_error());
        }
        let mapped = Self::map(fd, create);
        // SAFETY: our own descriptor; the mapping (if any) outlives it.
        unsafe { libc::close(fd) };
        if mapped.is_err() && create.is_some() {
            // SAFETY: the object this call created.
            unsafe { libc::shm_unlink(c_name.as_ptr()) };
        }
        mapped
    }

    fn map(fd: libc::c_int, create: Option<usize>) -> std::io::Result<Self> {
        let bytes = match create {
            Some(bytes) => {
                // SAFETY: sizes our own fresh object.
                if unsafe { libc::ftruncate(fd, bytes as libc::off_t) } != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                bytes
            }
            None => {
                // SAFETY: all-zero bytes are a valid stat, which the call fills in.
                let mut st: libc::stat = unsafe { std::mem::zeroed() };
                // SAFETY: a valid descriptor and a writable stat.
                if unsafe { libc::fstat(fd, &mut st) } != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                st.st_size as usize
            }
        };
        if bytes < HEADER_AT {
            return Err(std::io::Error::other("not a lane yet"));
        }
        // SAFETY: a shared mapping of the whole object, read and written.
        let base = unsafe {
            libc::mmap(std::ptr::null_mut(), bytes, libc::PROT_READ | libc::PROT_WRITE, libc::MAP_SHARED, fd, 0)
        };
        if base == libc::MAP_FAILED {
            return Err(std::io::Error::last_os_error());
        }
        let base = NonNull::new(base.cast()).ok_or_else(|| std::io::Error::other("null mapping"))?;
        Ok(Self { base, bytes })
    }

    fn control(&self) -> &Control {
        // SAFETY: the mapping is at least HEADER_AT bytes (checked in
        // `map`), page-aligned, and Control is all atomics (zeroed memory
        // is a valid one), so shared references across processes are sound.
        unsafe { self.base.cast::<Control>().as_ref() }
    }

    fn at(&self, offset: usize) -> *mut u8 {
        // SAFETY: callers stay inside the mapping (the slot's layout,
        // checked against its size when the lane is opened).
        unsafe { self.base.as_ptr().add(offset) }
    }

    fn wake_all(&self) {
        super::futex::wake(&self.control().written, i32::MAX);
    }
}

impl Drop for Mapping {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `map`, unmapped once.
        unsafe { libc::munmap(self.base.as_ptr().cast(), self.bytes) };
    }
}

/// The writing end: the lane of one outlet.
pub(crate) struct Writer<H: Header> {
    mapping: Mapping,
    name: CString,
    capacity: usize,
    header: PhantomData<H>,
}

/// Creates the lane of `topic` that node `writer` writes, for messages of
/// up to `values` values.
pub(crate) fn writer<H: Header>(
    domain: &Domain,
    topic: &str,
    writer: &UniqueNodeId,
    values: usize,
) -> Result<Writer<H>, BusError> {
    let name = name(domain, topic, writer);
    let mapping = Mapping::new(&name, Some(segment_bytes::<H>(values)))
        .map_err(|e| BusError::message(topic, format!("lane /dev/shm{name}: {e}")))?;
    let control = mapping.control();
    control.capacity.store(values as u64, Ordering::Relaxed);
    control.magic.store(MAGIC, Ordering::Release);
    let name = CString::new(name).map_err(|e| BusError::new(topic, e))?;
    Ok(Writer { mapping, name, capacity: values, header: PhantomData })
}

impl<H: Header> Writer<H> {
    /// Wakes every reader asleep on the lane.
    pub(crate) fn wake(&self) {
        self.mapping.wake_all();
    }

    /// Readers on the lane.
    pub(crate) fn attached(&self) -> usize {
        self.mapping.control().attached.load(Ordering::Relaxed) as usize
    }

    /// Copies the message into the slot under the sequence lock (values
    /// past the outlet's length are not carried), then counts it on the
    /// word; nobody is woken yet.
    pub(crate) fn write(&self, header: &H, parts: &[&[f64]]) {
        let control = self.mapping.control();
        let version = control.version.load(Ordering::Relaxed);
        control.version.store(version.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        // SAFETY: the header's place in the mapping; readers copy it only
        // under the lock, and discard what they copied while it was odd or
        // moved.
        unsafe { self.mapping.at(HEADER_AT).cast::<H>().write_volatile(*header) };
        let values = self.mapping.at(values_at::<H>()).cast::<f64>();
        let mut at = 0;
        for &v in parts.iter().flat_map(|p| p.iter()).take(self.capacity) {
            // SAFETY: at < capacity: inside the slot (as above).
            unsafe { values.add(at).write_volatile(v) };
            at += 1;
        }
        control.len.store(at as u64, Ordering::Relaxed);
        let count = control.count.load(Ordering::Relaxed);
        control.count.store(count + 1, Ordering::Relaxed);
        control.version.store(version.wrapping_add(2), Ordering::Release);
        control.written.fetch_add(1, Ordering::Release);
    }
}

impl<H: Header> Drop for Writer<H> {
    /// Closes the lane, wakes its readers (they go back to the topic's
    /// listener, and look for a new writer) and removes its name.
    fn drop(&mut self) {
        let control = self.mapping.control();
        control.closed.store(1, Ordering::Release);
        control.written.fetch_add(1, Ordering::Release);
        self.mapping.wake_all();
        // SAFETY: the object this writer created; readers keep their mappings.
        unsafe { libc::shm_unlink(self.name.as_ptr()) };
    }
}

/// How a reader's sleep on its lane ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Slept {
    /// A message not read yet is in the slot.
    News,
    /// The timeout passed, or a signal came.
    Quiet,
    /// The writer has ended.
    Ended,
}

/// The reading end.
pub(crate) struct Reader<H: Header> {
    mapping: Mapping,
    writer: UniqueNodeId,
    capacity: usize,
    /// The number of the message read last.
    last: Cell<u64>,
    /// The message copied out of the slot.
    copy: RefCell<(H, Vec<f64>)>,
}

/// The reading end of the lane of `topic` that node `writer` writes, if it
/// made one; what it holds counts as read if `seen` (as
/// [`super::board::reader`]).
pub(crate) fn reader<H: Header>(
    domain: &Domain,
    topic: &str,
    writer: UniqueNodeId,
    seen: bool,
) -> Option<Box<dyn Read<H>>> {
    let mapping = Mapping::new(&name(domain, topic, &writer), None).ok()?;
    let control = mapping.control();
    if control.magic.load(Ordering::Acquire) != MAGIC {
        return None;
    }
    let capacity = control.capacity.load(Ordering::Relaxed) as usize;
    if mapping.bytes < segment_bytes::<H>(capacity) {
        return None;
    }
    control.attached.fetch_add(1, Ordering::Relaxed);
    let count = control.count.load(Ordering::Acquire);
    Some(Box::new(Reader {
        writer,
        capacity,
        last: Cell::new(if seen { count } else { 0 }),
        copy: RefCell::new((H::default(), vec![0.0; capacity])),
        mapping,
    }))
}

impl<H: Header> Reader<H> {
    /// Copies the slot out under the sequence lock; its message's number,
    /// or `None` if no whole copy could be made in [`COPY_TRIES`] (a
    /// writer killed in the middle of a write leaves the lock odd for
    /// good). While the lock is held the reader yields: on one CPU the
    /// writer can only finish if the reader lets it run.
    fn copy_out(&self) -> Option<u64> {
        let control = self.mapping.control();
        let mut copy = self.copy.borrow_mut();
        let (header, values) = &mut *copy;
        for _ in 0..COPY_TRIES {
            let version = control.version.load(Ordering::Acquire);
            if version % 2 == 1 {
                std::thread::yield_now();
                continue;
            }
            // SAFETY: the slot's places in the mapping (its layout was
            // checked against the mapping's size when it was opened); a
            // copy made while the writer wrote is discarded below.
            *header = unsafe { self.mapping.at(HEADER_AT).cast::<H>().read_volatile() };
            let len = (control.len.load(Ordering::Relaxed) as usize).min(self.capacity);
            let slot = self.mapping.at(values_at::<H>()).cast::<f64>();
            values.truncate(0);
            // SAFETY: i < len <= capacity: inside the slot.
            values.extend((0..len).map(|i| unsafe { slot.add(i).read_volatile() }));
            let count = control.count.load(Ordering::Relaxed);
            fence(Ordering::Acquire);
            if control.version.load(Ordering::Relaxed) == version {
                return Some(count);
            }
        }
        None
    }
}

/// How often a reader tries to copy a message out before it gives it up.
const COPY_TRIES: usize = 1000;

impl<H: Header> Read<H> for Reader<H> {
    fn read_new(&self, f: &mut dyn FnMut(&Message<'_, H>)) -> bool {
        if !self.has_news() {
            return false;
        }
        let Some(count) = self.copy_out() else {
            // Never whole: the message is dropped, and counts as read (its
            // writer is gone, or the next message replaces it).
            self.last.set(self.mapping.control().count.load(Ordering::Acquire));
            return false;
        };
        self.last.set(count);
        let copy = self.copy.borrow();
        f(&Message { header: copy.0, values: &copy.1 });
        true
    }

    fn has_news(&self) -> bool {
        self.mapping.control().count.load(Ordering::Acquire) != self.last.get()
    }

    fn orphaned(&self) -> bool {
        self.mapping.control().closed.load(Ordering::Acquire) != 0
    }

    fn writer(&self) -> UniqueNodeId {
        self.writer
    }

    /// One `FUTEX_WAIT` while the word holds what it held when no new
    /// message was there (a message written meanwhile moved it: the wait
    /// returns at once).
    fn sleep(&self, timeout: Duration) -> Option<Slept> {
        let control = self.mapping.control();
        loop {
            let word = control.written.load(Ordering::Acquire);
            if self.has_news() {
                return Some(Slept::News);
            }
            if self.orphaned() {
                return Some(Slept::Ended);
            }
            if let Err(e) = super::futex::wait_while(&control.written, word, Some(timeout))
                && e != libc::EAGAIN
            {
                // ETIMEDOUT or EINTR (a signal: the caller looks at it).
                return Some(if self.has_news() { Slept::News } else { Slept::Quiet });
            }
        }
    }
}

impl<H: Header> Drop for Reader<H> {
    fn drop(&mut self) {
        self.mapping.control().attached.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Removes the lanes of `domain` whose writer's node is not alive (a
/// killed writer never closes its own); readers that still map one keep
/// it. A writer's node is alive before it makes its lane, so none of a
/// live one goes.
pub(crate) fn remove_orphans(domain: &Domain) {
    let Ok(alive) = super::nodes::ids(domain, true) else { return };
    let alive: Vec<String> = alive.iter().map(|id| format!(".lane.{id}")).collect();
    let prefix = domain.prefix();
    let Ok(entries) = std::fs::read_dir("/dev/shm") else { return };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        if file.starts_with(&prefix)
            && file.contains(".lane.")
            && !alive.iter().any(|end| file.ends_with(end.as_str()))
            && let Ok(c_name) = CString::new(format!("/{file}"))
        {
            // SAFETY: a NUL-terminated name of the domain's.
            unsafe { libc::shm_unlink(c_name.as_ptr()) };
        }
    }
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use iceoryx2::prelude::*;

    use super::*;
    use crate::message::{OwnedState, StateHeader};

    /// A writer killed in the middle of a write leaves the lock odd: its
    /// reader gives the message up and then sleeps, instead of spinning
    /// on it for good.
    #[test]
    fn a_write_left_half_done_is_given_up_not_spun_on() {
        let domain = Domain::new(&format!("t{}-lane-torn", std::process::id())).expect("domain");
        {
            let node = NodeBuilder::new().config(&domain.config()).create::<ipc::Service>().expect("node");
            let lane = writer::<StateHeader>(&domain, "t/lane", node.id(), 4).expect("writer");
            let read = reader::<StateHeader>(&domain, "t/lane", *node.id(), true).expect("reader");
            let state = OwnedState::new(1, 0, &[1.0, 2.0], &[0.0, 0.0]);
            lane.write(&state.header, &[&state.values]);
            let mut got = Vec::new();
            assert!(read.read_new(&mut |m| got.push(m.header.seq)), "a whole message");
            assert_eq!(got, [1]);
            // The next write, stopped half-way: the lock odd, the count moved.
            let control = lane.mapping.control();
            control.version.fetch_add(1, Ordering::Relaxed);
            control.count.fetch_add(1, Ordering::Relaxed);
            assert!(read.has_news());
            assert!(!read.read_new(&mut |_| panic!("a half-written message was handed out")), "given up");
            assert!(!read.has_news(), "and counted as read");
            let start = Instant::now();
            assert_eq!(read.sleep(Duration::from_millis(30)), Some(Slept::Quiet), "sleeps, not news");
            assert!(start.elapsed() >= Duration::from_millis(29), "slept {:?}", start.elapsed());
        }
        let left = crate::cleanup::remove_leftovers(&domain).expect("cleanup");
        assert!(left.is_empty(), "{left:?}");
    }
}
