//! The noise-robustness study: PDP against LQR under band-limited sensor
//! noise, run through the process stack (the paper's Fig. 8, measured).
//!
//! - [`study`]: the plan, one stack run per (noise level, seed, controller),
//!   each with its summary file, so an interrupted study resumes where it
//!   stopped.
//! - [`summary`]: the part of plant-proc's run summary the report reads.
//! - [`stats`]: means and Student-t confidence intervals across seeds.
//! - [`analysis`]: each cell's figures beside the linearized prediction
//!   (designer::noise), and the ranking of the controllers per level.
//! - [`report`]: `report.md`, `results.json`, `results.csv` and the figures.

pub mod analysis;
pub mod report;
pub mod stats;
pub mod study;
pub mod summary;
