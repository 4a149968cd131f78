//! Helpers of the stack's integration tests: the in-process reference loop,
//! a counting allocator, fault injection (SIGKILL by PID, the plant's events),
//! and process sets started, watched and stopped by PID in a domain of
//! their own.

pub mod counting;
pub mod faults;
pub mod reference;
pub mod stack;
