//! Helpers of the stack's integration tests: the in-process reference loop,
//! a counting allocator, fault injection (SIGKILL by PID, the plant's events),
//! and process sets started, watched and stopped by PID in a domain of
//! their own, and hosts on one machine (network and mount namespaces).

pub mod counting;
pub mod faults;
pub mod hosts;
pub mod reference;
pub mod stack;
