//! The paper's double inverted pendulum as printed in §4.2, for tests and
//! benchmarks that check against the printed numbers (not the plant file):
//! `theta'' + K~ theta = B~ u` (Eq. 55), `Kp` of Eq. (62), `Kdp = [13.4, -22.5]`.

#![allow(dead_code)]

use designer::closed_loop::DelayedSecondOrder;
use nalgebra::{DMatrix, dmatrix};

/// K~ of Eq. (56) with Table 1, as printed.
pub fn k_tilde() -> DMatrix<f64> {
    dmatrix![-73.48748611, 19.35811443; 39.98583803, -39.35662109]
}

/// B~ of Eq. (56) with Table 1, as printed.
pub fn b_tilde() -> DMatrix<f64> {
    dmatrix![5.52340527; -0.06420581]
}

/// The loop under `u = -Kp theta - Kdp [theta - theta(t - tau)]` (Eq. 28):
/// `K = K~ + B~ (Kp + Kdp)`, `K_d = -B~ Kdp`.
pub fn closed_loop(tau: f64) -> DelayedSecondOrder {
    let (k, b) = (k_tilde(), b_tilde());
    let kp = dmatrix![41.0562, -32.4579];
    let kdp = dmatrix![13.4, -22.5];
    DelayedSecondOrder {
        mass: DMatrix::identity(2, 2),
        damping: DMatrix::zeros(2, 2),
        stiffness: &k + &b * (&kp + &kdp),
        delayed_stiffness: -(&b * &kdp),
        tau,
    }
}
