//! Step 2 of §3.2: the sensitivity of each step-1 eigenvalue to the delay at
//! `tau = 0`, as linear inequalities on the delayed gain `Kdp`
//! (Eqs. 31-36; damped plants, Remark 4 and Eq. 44).
//!
//! By Lemma 2 (Eq. 33) on `E(s, tau) = s^2 M + s C + K + B (Kp + Kdp) - B Kdp e^{-s tau}`
//! (Eq. 30), at `tau = 0`:
//! `ds/dtau = -s z^H B Kdp y / z^H (2 s M + C) y`,
//! which for an undamped plant (`s = i omega`) is Eq. (35),
//! `-z^H B Kdp y / (2 z^H M y)`. Every eigenvalue moves left as the delay
//! grows from 0 iff `c_j . vec(Kdp) > 0` for every j, with
//! `c_j[a n + b] = Re(s (z^H B)_a y_b / z^H (2 s M + C) y)` (so that
//! `Re ds_j/dtau = -c_j . vec(Kdp)`). Eq. (36) is the same inequality times
//! the positive `2 z^T M y`; its `2n` inequalities are conjugate pairs, so
//! one per pair is kept.

use models::LinearPlant;
use nalgebra::{DMatrix, DVector};

use crate::spectrum::C64;
use crate::under::step1::Eigenpair;

/// One inequality `coeffs . vec(Kdp) > 0` (Kdp row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// The eigenvalue it moves (`i omega` when undamped).
    pub s: C64,
    /// `c_j`, of length m n.
    pub coeffs: Vec<f64>,
}

impl Sensitivity {
    /// `Re ds/dtau` at `tau = 0` for this eigenvalue under `kdp`.
    pub fn rate(&self, kdp: &DMatrix<f64>) -> f64 {
        -self.value(kdp)
    }

    /// `c_j . vec(Kdp)` (must be > 0).
    pub fn value(&self, kdp: &DMatrix<f64>) -> f64 {
        let flat: Vec<f64> = kdp.row_iter().flat_map(|r| r.iter().copied().collect::<Vec<_>>()).collect();
        self.coeffs.iter().zip(&flat).map(|(c, k)| c * k).sum()
    }
}

/// The inequalities of every step-1 eigenpair.
pub fn sensitivities(plant: &LinearPlant, eigenpairs: &[Eigenpair]) -> Vec<Sensitivity> {
    let c = |m: &DMatrix<f64>| m.map(C64::from);
    let (mass, damping, input) = (c(&plant.mass), c(&plant.damping), c(&plant.input));
    eigenpairs
        .iter()
        .map(|e| {
            let (y, z) = (DVector::from_column_slice(&e.right), DVector::from_column_slice(&e.left));
            let denominator = (z.adjoint() * (&mass * (e.s * 2.0) + &damping) * &y)[(0, 0)];
            let zb = z.adjoint() * &input;
            let coeffs = zb.iter().flat_map(|za| y.iter().map(move |yb| (e.s * za * yb / denominator).re)).collect();
            Sensitivity { s: e.s, coeffs }
        })
        .collect()
}

/// The first inequality that `kdp` violates (index, value), if any.
pub fn first_violation(sensitivities: &[Sensitivity], kdp: &DMatrix<f64>) -> Option<(usize, f64)> {
    sensitivities.iter().enumerate().map(|(j, s)| (j, s.value(kdp))).find(|(_, v)| !(*v > 0.0))
}
