//! What the engine analyses: a delay equation given by its first-order
//! form (which collocation discretizes) and its characteristic matrix in
//! the smallest size (on which every root is refined).

use nalgebra::DMatrix;

use super::SpectrumError;
use super::characteristic::CharacteristicMatrix;
use super::dde::Dde;
use crate::closed_loop::DelayedSecondOrder;

/// A linear retarded delay equation whose characteristic roots the engine
/// computes.
///
/// The first `n` components of the first-order state at `theta = 0` must
/// be the null vector of the characteristic matrix (n x n) at a root: for a
/// first-order DDE the whole state, for a second-order system the
/// positions `q`.
pub trait DelayEquation {
    /// The first-order form `x' = A0 x + sum_k A_k x(t - tau_k)`.
    fn first_order(&self) -> Result<Dde, SpectrumError>;

    /// The characteristic matrix in its smallest form.
    fn characteristic_matrix(&self) -> Result<CharacteristicMatrix, SpectrumError>;
}

impl<T: DelayEquation + ?Sized> DelayEquation for &T {
    fn first_order(&self) -> Result<Dde, SpectrumError> {
        (**self).first_order()
    }

    fn characteristic_matrix(&self) -> Result<CharacteristicMatrix, SpectrumError> {
        (**self).characteristic_matrix()
    }
}

/// `x' = A0 x + sum_k A_k x(t - tau_k)`: `Delta(s) = s I - A0 - sum_k A_k e^{-s tau_k}`.
impl DelayEquation for Dde {
    fn first_order(&self) -> Result<Dde, SpectrumError> {
        let finite = |m: &DMatrix<f64>| m.iter().all(|v| v.is_finite());
        let d = self.a0.nrows();
        let ok = self.a0.ncols() == d
            && finite(&self.a0)
            && self.delayed.iter().all(|(t, a)| t.is_finite() && *t >= 0.0 && finite(a) && a.shape() == (d, d));
        ok.then(|| self.clone()).ok_or(SpectrumError::BadInput)
    }

    fn characteristic_matrix(&self) -> Result<CharacteristicMatrix, SpectrumError> {
        Ok(CharacteristicMatrix::first_order(&self.first_order()?))
    }
}

/// `M q'' + C q' + K q + K_d q(t - tau) = 0`: the n x n matrix
/// `M s^2 + C s + K + K_d e^{-s tau}` of Eq. (30), and the balanced
/// first-order form of [`DelayedSecondOrder::to_dde`].
impl DelayEquation for DelayedSecondOrder {
    fn first_order(&self) -> Result<Dde, SpectrumError> {
        self.check()?;
        self.to_dde().map_err(|_| SpectrumError::SingularLeading)
    }

    fn characteristic_matrix(&self) -> Result<CharacteristicMatrix, SpectrumError> {
        self.check()?;
        // As in `to_dde`: without a delay (or a delayed term) it is an ODE.
        let no_delay = self.tau == 0.0 || self.delayed_stiffness.iter().all(|v| *v == 0.0);
        let (stiffness, delayed) = if no_delay {
            (&self.stiffness + &self.delayed_stiffness, vec![])
        } else {
            (self.stiffness.clone(), vec![(self.tau, self.delayed_stiffness.clone())])
        };
        CharacteristicMatrix::second_order(&self.mass, &self.damping, &stiffness, delayed)
    }
}

impl DelayedSecondOrder {
    fn check(&self) -> Result<(), SpectrumError> {
        let n = self.mass.nrows();
        let matrices = [&self.mass, &self.damping, &self.stiffness, &self.delayed_stiffness];
        let ok = n > 0
            && matrices.iter().all(|m| m.shape() == (n, n) && m.iter().all(|v| v.is_finite()))
            && self.tau.is_finite()
            && self.tau >= 0.0;
        ok.then_some(()).ok_or(SpectrumError::BadInput)
    }
}
