//! Contracts between the programs of the PDP toolkit.
//!
//! For now: the schemas of plant files (`plants/*.toml`) and controller files
//! (`controllers/*.toml`), parsed strictly (`deny_unknown_fields`) and
//! validated, so that a typo or an inconsistent matrix is reported with the
//! file and the field instead of being silently defaulted.
//!
//! ```
//! let plant = wire::PlantFile::from_toml_str(
//!     "inline.toml",
//!     "[linear]\nmass = [[1.0]]\nstiffness = [[-2.0]]\ninput = [[1.0]]\n",
//! ).unwrap();
//! assert_eq!(plant.dof(), 1);
//! ```

mod controller_file;
mod error;
pub mod law;
mod matrix;
mod plant_file;
pub mod timing_model;

pub use controller_file::{ControllerFile, FilteredDerivative, KalmanFilter, LqrLaw, PdpLaw};
pub use error::{FileError, read_text};
pub use matrix::Matrix;
pub use plant_file::{
    DipCartParams, LinearPlantSpec, ManipulatorParams, ModelSpec, PlantFile, PublishedDesign, TwoLinkParams,
};

pub mod cli;
