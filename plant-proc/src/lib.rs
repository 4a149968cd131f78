//! The plant simulator's per-tick logic, free of IPC: `main` does the bus,
//! the pacing and the signals; the in-process reference loop calls the same
//! functions.
//!
//! - [`run`]: one run: the plant, its tick policy, statistics and traces,
//!   tick by tick.
//! - [`policy`]: the tick policy every loop calls: admission, zero-order
//!   hold from the arrival instant, misses, the watchdog's safe state.
//! - [`sim`]: the plant model integrated over one tick with the commands
//!   held from the instant they arrived (zero-order hold).
//! - [`stats`]: the run summary (steady-state RMS and peaks, latency
//!   percentiles, deadline misses, sequence gaps, faults).
//! - [`trace`]: every tick's state and input, for comparison and plotting.
//! - [`timing`]: the timing trace (what the plant saw of the loop's
//!   timing), its replay schedule, and synthetic timing from a model.
//! - [`validate`]: commands rejected (non-finite) or clamped (input limit).
//! - [`watchdog`]: the safe state after too many missed commands.

pub mod policy;
pub mod run;
pub mod sim;
pub mod stats;
pub mod timing;
pub mod trace;
pub mod validate;
pub mod watchdog;
