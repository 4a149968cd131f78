//! Design and exact analysis of position and delayed position (PDP) feedback,
//! after Liu & Hu (2008), "Stabilization of linear undamped systems via
//! position and delayed position feedbacks", J. Sound Vib. 312, 509-525.
//!
//! Pure mathematics: no IPC, no threads, no printing.
//!
//! ```
//! use designer::spectrum::{Dde, SpectrumOptions, rightmost};
//! use nalgebra::DMatrix;
//! // x'(t) = -x(t - 1): rightmost roots -0.3181 +- 1.3372i (Lambert W, W0).
//! let dde = Dde { a0: DMatrix::zeros(1, 1), delayed: vec![(1.0, DMatrix::from_element(1, 1, -1.0))] };
//! let spectrum = rightmost(&dde, 0.5, &SpectrumOptions::default()).unwrap();
//! assert!((spectrum.abscissa() + 0.3181315052047641).abs() < 1e-12);
//! ```

pub mod care;
pub mod chart;
pub mod chart_svg;
pub mod closed_loop;
pub mod critical;
pub mod dare;
mod eigen;
pub mod fully;
pub mod lyapunov;
pub mod modal;
pub mod mode;
pub mod noise;
pub mod pade;
pub mod pareto;
pub mod position_only;
pub mod sampled;
pub mod simulate;
pub mod spectrum;
pub mod sweep;
pub mod under;
