//! The noise-robustness study: PDP against LQR and the position-only
//! estimators under band-limited sensor noise, run through the process
//! stack under timings from ideal to this machine's wall clock (the paper's
//! Fig. 8, measured).
//!
//! - [`study`]: the plan, one stack run per (timing, noise level, seed,
//!   controller), each with its summary file, so an interrupted study
//!   resumes where it stopped.
//! - [`summary`]: the part of plant-proc's run summary the report reads.
//! - [`stats`]: means and Student-t confidence intervals across seeds.
//! - [`analysis`]: each cell's figures beside the exact sampled prediction
//!   for its timing (designer::sampled), and the ranking of the controllers
//!   per timing and level.
//! - [`crossover`]: where PDP overtakes each position-only competitor as
//!   the miss probability grows.
//! - [`report`]: `report.md`, `results.json`, `results.csv` and the figures.

pub mod analysis;
pub mod crossover;
pub mod report;
pub mod stats;
pub mod study;
pub mod summary;
