//! The plant simulator's per-tick logic, free of IPC: `main` does the bus,
//! the pacing and the signals; the in-process reference loop calls the same
//! functions.
//!
//! - [`run`]: one run: the plant, its statistics and trace, tick by tick.
//! - [`sim`]: the plant model integrated over one tick with the commands
//!   held from the instant they arrived (zero-order hold).
//! - [`stats`]: the run summary (steady-state RMS and peaks, latency
//!   percentiles, deadline misses, sequence gaps, faults).
//! - [`trace`]: every tick's state and input, for comparison and plotting.
//! - [`validate`]: commands rejected (non-finite) or clamped (input limit).
//! - [`watchdog`]: the safe state after too many missed commands.

pub mod run;
pub mod sim;
pub mod stats;
pub mod trace;
pub mod validate;
pub mod watchdog;
