//! Delayed closed loops of second-order plants, in the form the spectrum
//! engine analyses:
//!
//! `M q'' + C q' + K q + K_d q(t - tau) = 0`.
//!
//! With the canonical PDP law `u = -P q - D q(t - tau)` on
//! `M q'' + C q' + K q = B u` this is `K = K_plant + B P`, `K_d = B D`
//! (Eq. 28 in the §3.2 convention); with LQR `u = -K_q q - K_v q'` it is an
//! ODE with `C = C_plant + B K_v`, `K = K_plant + B K_q`.

use models::LinearPlant;
use nalgebra::DMatrix;

use crate::spectrum::Dde;

/// A gain as a controller file writes it (an array of rows), as a matrix.
pub fn gain_matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_row_iterator(rows.len(), rows.first().map_or(0, Vec::len), rows.iter().flatten().copied())
}

/// `M q'' + C q' + K q + K_d q(t - tau) = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayedSecondOrder {
    /// M, symmetric positive definite.
    pub mass: DMatrix<f64>,
    /// C.
    pub damping: DMatrix<f64>,
    /// K (undelayed stiffness, control included).
    pub stiffness: DMatrix<f64>,
    /// K_d (delayed stiffness).
    pub delayed_stiffness: DMatrix<f64>,
    /// tau >= 0, s.
    pub tau: f64,
}

/// The mass matrix is singular.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the mass matrix is singular")]
pub struct SingularMass;

impl DelayedSecondOrder {
    /// The plant under the canonical PDP law `u = -P q - D q(t - tau)`.
    pub fn pdp(plant: &LinearPlant, p: &DMatrix<f64>, d: &DMatrix<f64>, tau: f64) -> Self {
        Self {
            mass: plant.mass.clone(),
            damping: plant.damping.clone(),
            stiffness: &plant.stiffness + &plant.input * p,
            delayed_stiffness: &plant.input * d,
            tau,
        }
    }

    /// The plant under the LQR law `u = -K [q; q']` (K is m x 2n).
    pub fn lqr(plant: &LinearPlant, k: &DMatrix<f64>) -> Self {
        let n = plant.mass.nrows();
        let b = &plant.input;
        Self {
            mass: plant.mass.clone(),
            damping: &plant.damping + b * k.columns(n, n),
            stiffness: &plant.stiffness + b * k.columns(0, n),
            delayed_stiffness: DMatrix::zeros(n, n),
            tau: 0.0,
        }
    }

    /// The first-order form in the balanced state `x = [q; q' / w]`:
    /// `A0 = [[0, w I], [-M^-1 K / w, -M^-1 C]]`, `A1 = [[0, 0], [-M^-1 K_d / w, 0]]`,
    /// with `w = sqrt(|M^-1 K| + |M^-1 K_d|)`. The roots are those of
    /// `[q; q']`; the scaling makes the norms, and so the disc bound on the
    /// roots and the collocation size, grow like `sqrt(|K|)` instead of `|K|`.
    pub fn to_dde(&self) -> Result<Dde, SingularMass> {
        let n = self.mass.nrows();
        let lu = self.mass.clone().lu();
        let solve = |m: &DMatrix<f64>| lu.solve(m).ok_or(SingularMass);
        let (mk, mc, mkd) = (solve(&self.stiffness)?, solve(&self.damping)?, solve(&self.delayed_stiffness)?);
        let norm = |m: &DMatrix<f64>| m.clone().svd(false, false).singular_values.max();
        let w = (norm(&mk) + norm(&mkd)).sqrt();
        let w = if w.is_finite() && w > 0.0 { w } else { 1.0 };
        let mut a0 = DMatrix::zeros(2 * n, 2 * n);
        a0.view_mut((0, n), (n, n)).fill_diagonal(w);
        a0.view_mut((n, 0), (n, n)).copy_from(&(-mk / w));
        a0.view_mut((n, n), (n, n)).copy_from(&-mc);
        let no_delay = self.tau == 0.0 || mkd.iter().all(|v| *v == 0.0);
        let mut a1 = DMatrix::zeros(2 * n, 2 * n);
        a1.view_mut((n, 0), (n, n)).copy_from(&(-mkd / w));
        Ok(if no_delay { Dde { a0: a0 + a1, delayed: vec![] } } else { Dde { a0, delayed: vec![(self.tau, a1)] } })
    }
}
