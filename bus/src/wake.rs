//! How a domain's processes wake each other: the event concept under every
//! topic, and how an inlet sleeps on it. All four block in the kernel
//! (nobody busy-polls) and keep iceoryx2's dead-node clean-up; the streams
//! keep iceoryx2's lost-wake-up protocol, and a lane has its own (a reader
//! sleeps only while the word it checked has not moved).
//! `scripts/bench-latency.sh --wake-paths` measures them side by side, and
//! the default is the fastest there.

/// The wake path of a domain (every process of a run must use the same
/// event concept: the first to open a topic records it, and a process that
/// asks for the other is refused with a line naming both).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum WakePath {
    /// The loop's hops on [`super::lane`]s (the newest message and one
    /// futex word in a segment of the writer's own: no iceoryx2 code on
    /// the hop, as the operating system's floor), the streams on the
    /// futex concept.
    #[default]
    Lane,
    /// A futex word in the listener's shared segment
    /// ([`super::futex_event`]): one `FUTEX_WAKE`, one `FUTEX_WAIT` a hop,
    /// under iceoryx2's event protocol; the loop's hops on blackboards.
    Futex,
    /// iceoryx2's unix-datagram event, waited on with `ppoll` on the
    /// listener's socket and one non-blocking `try_wait`: three system
    /// calls a hop (send, poll, receive).
    FdPoll,
    /// iceoryx2's unix-datagram event and its `Listener::timed_wait`, which
    /// switches the socket to blocking and back and sets its receive
    /// timeout on every wait: about ten system calls a hop.
    TimedWait,
}

impl WakePath {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lane => "lane",
            Self::Futex => "futex",
            Self::FdPoll => "fd-poll",
            Self::TimedWait => "timed-wait",
        }
    }

    /// The event concept it uses, as recorded on each topic.
    pub fn concept(self) -> &'static str {
        match self {
            Self::Lane => "futex-lane",
            Self::Futex => "futex",
            Self::FdPoll | Self::TimedWait => "unix-datagram",
        }
    }
}
