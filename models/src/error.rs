//! Errors made when building a plant model from its description.

/// Why a [`crate::Plant`] or [`crate::LinearModel`] could not be built.
///
/// A plant file validated by [`wire::PlantFile::load`] never produces one;
/// these cover files built by hand and matrices passed in directly.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The plant file has neither `[model]` nor `[linear]`, or both.
    #[error("a plant needs exactly one of [model] and [linear]")]
    NotExactlyOneModel,
    /// A matrix has the wrong shape (ragged rows, or a size that does not fit
    /// the others).
    #[error("{field}: {detail}")]
    Shape {
        /// The matrix, e.g. `linear.stiffness`.
        field: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// A matrix entry or a parameter is NaN or infinite.
    #[error("{field}: not a finite number")]
    NotFinite {
        /// The matrix or parameter.
        field: &'static str,
    },
    /// The mass matrix `M` is not positive definite (Cholesky failed).
    #[error("linear.mass: must be positive definite")]
    MassNotPositiveDefinite,
    /// A parameter of a two-link mechanism (Table 1) is out of range.
    #[error("model.{field}: must be a finite positive number, got {value}")]
    BadParameter {
        /// The parameter's field name in the plant file.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}
