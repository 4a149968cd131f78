//! Plant models for the PDP feedback toolkit (Liu & Hu 2008, "Stabilization
//! of linear undamped systems via position and delayed position feedbacks").
//!
//! Every plant is written `M(q) q'' + p(q, q') = B(q) u`:
//!
//! - [`Plant::Manipulator`]: the two-link robotic manipulator of §4.1
//!   (Eqs. 45-46), torques at both joints;
//! - [`Plant::DipCart`]: the double inverted pendulum on a cart of §4.2
//!   (Eq. 54), driven by the cart's acceleration;
//! - [`Plant::Linear`]: `M q'' + C q' + K q = B u` given by its matrices
//!   (Eq. 1), of any size.
//!
//! The mechanisms ([`TwoLink`]) are derived from their Lagrangian and keep the
//! paper's common factor 3 (M, p, B, energy and torques are three times the
//! physical ones), so its numbers reproduce; the Coriolis terms correct a slip
//! in Eq. (46) (see [`TwoLink::bias`]). [`Plant::linearize`] gives the
//! designer `M q'' + C q' + K q = B u` at the upright equilibrium (Eqs. 47-48,
//! 55-56) from the same functions the simulator integrates with [`Rk4`].
//!
//! ```
//! use models::{Plant, Rk4};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let file = wire::PlantFile::from_toml_str(
//!     "dip-cart.toml",
//!     "[model]\nkind = \"dip-cart\"\nlink1_mass = 0.035\nlink2_mass = 0.1302\n\
//!      lump_mass = 0.223\nlink1_length = 0.185\nlink2_length = 0.51\ngravity = 9.8\n",
//! )?;
//! let plant = Plant::from_file(&file);
//! assert_eq!((plant.dof(), plant.inputs()), (2, 1));
//!
//! // Eq. (56): B̃ = M⁻¹ B at the upright equilibrium.
//! let lin = plant.linearize();
//! let b_tilde = lin.mass.clone().lu().solve(&lin.input).ok_or("singular M")?;
//! assert!((b_tilde[0] - 5.52340527).abs() < 1e-8);
//!
//! // Free fall from a small tilt, 1 ms steps, the cart held still.
//! let (mut q, mut qd) = ([0.01, 0.0], [0.0, 0.0]);
//! let e0 = plant.energy(&q, &qd);
//! let mut rk4 = Rk4::new(plant.dof());
//! for _ in 0..100 {
//!     rk4.step(&plant, &mut q, &mut qd, &[0.0], 1e-3);
//! }
//! assert!(q[0] > 0.01);
//! assert!((plant.energy(&q, &qd) - e0).abs() < 1e-12 * e0.abs());
//! # Ok(())
//! # }
//! ```

mod error;
mod linear;
mod linearize;
mod plant;
mod rk4;
mod two_link;

pub use error::ModelError;
pub use linear::LinearModel;
pub use linearize::{DIFFERENCE_STEP, LinearPlant, numerical_jacobians};
pub use plant::Plant;
pub use rk4::Rk4;
pub use two_link::TwoLink;
