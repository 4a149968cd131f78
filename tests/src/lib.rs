//! Helpers of the stack's integration tests: the in-process reference loop,
//! a counting allocator,
//! and process sets started, watched and stopped by PID in a domain of
//! their own.

pub mod counting;
pub mod reference;
pub mod stack;
