//! Step 1 of §3.2: the position feedback that puts every eigenvalue on the
//! imaginary axis (Eqs. 19-25, 57-63; Appendix A).
//!
//! The suboptimal output feedback of Kosut (the paper's Ref. [20]): with the
//! LQR gain `K_sf` of the first-order plant (Eqs. 57-58) and `V` solving the
//! Lyapunov equation (Eq. 60),
//! `(A_s - B_s K_sf) V + V (A_s - B_s K_sf)^T + Q = 0`,
//! the position gain is `Kp = K_sf V C_s^T (C_s V C_s^T)^-1` with
//! `C_s = [I, 0]` (Eq. 59).

use models::LinearPlant;
use nalgebra::DMatrix;

use crate::care::{CareError, lqr};
use crate::critical::direction::null_vector;
use crate::lyapunov::{LyapunovError, lyap};
use crate::spectrum::C64;

/// The result of step 1.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionFeedback {
    /// The LQR gain `K_sf` (m x 2n), `u = -K_sf [q; q']` (Eq. 57).
    pub lqr_gain: DMatrix<f64>,
    /// `Kp` (m x n), `u = -Kp q` (Eqs. 59, 61-62).
    pub kp: DMatrix<f64>,
    /// The eigenpairs of `M q'' + C q' + (K + B Kp) q = 0` with `Im s >= 0`,
    /// by ascending `|s|` (Eq. 63).
    pub eigenpairs: Vec<Eigenpair>,
    /// Every eigenvalue on the imaginary axis (to 1e-8 relative).
    pub on_axis: bool,
    /// All eigenvalues distinct.
    pub simple: bool,
    /// Condition (A.1): `z_j^T B != 0` for every j.
    pub a1: bool,
    /// Condition (A.2): the right eigenvectors `y_j` are linearly independent.
    pub a2: bool,
}

/// One eigenvalue of the step-1 loop with its right and left eigenvectors:
/// `E(s) y = 0`, `z^H E(s) = 0`, `E(s) = s^2 M + s C + K + B Kp` (Eq. A.3).
#[derive(Debug, Clone, PartialEq)]
pub struct Eigenpair {
    /// s (= i omega when undamped).
    pub s: C64,
    /// y, scaled so its largest entry is 1.
    pub right: Vec<C64>,
    /// z, scaled so its largest entry is 1.
    pub left: Vec<C64>,
}

/// Why step 1 failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Step1Error {
    /// The LQR problem has no solution (for instance, an uncontrollable pair).
    #[error("LQR (Eq. 57): {0}")]
    Lqr(#[from] CareError),
    /// The Lyapunov equation (Eq. 60) failed.
    #[error("Lyapunov equation (Eq. 60): {0}")]
    Lyapunov(#[from] LyapunovError),
    /// `C_s V C_s^T` is singular (Eq. 59).
    #[error("C_s V C_s^T is singular (Eq. 59)")]
    Singular,
    /// The weights have the wrong size.
    #[error("{0}")]
    Weights(String),
}

/// The first-order plant `x' = A_s x + B_s u`, `x = [q; q']` (Eq. 58):
/// `A_s = [[0, I], [-M^-1 K, -M^-1 C]]`, `B_s = [0; M^-1 B]`.
pub fn first_order_plant(plant: &LinearPlant) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let (n, m) = plant.input.shape();
    let lu = plant.mass.clone().lu();
    let (mk, mc, mb) = (lu.solve(&plant.stiffness)?, lu.solve(&plant.damping)?, lu.solve(&plant.input)?);
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&-mk);
    a.view_mut((n, n), (n, n)).copy_from(&-mc);
    let mut b = DMatrix::zeros(2 * n, m);
    b.view_mut((n, 0), (n, m)).copy_from(&mb);
    Some((a, b))
}

/// Step 1 with state weight `q` (2n x 2n) and input weight `r` (m x m).
pub fn position_feedback(
    plant: &LinearPlant,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<PositionFeedback, Step1Error> {
    let n = plant.mass.nrows();
    if q.shape() != (2 * n, 2 * n) || r.shape() != (plant.input.ncols(), plant.input.ncols()) {
        return Err(Step1Error::Weights(format!(
            "Q must be {0}x{0} and R {1}x{1}, got {2}x{3} and {4}x{5}",
            2 * n,
            plant.input.ncols(),
            q.nrows(),
            q.ncols(),
            r.nrows(),
            r.ncols()
        )));
    }
    let (a, b) = first_order_plant(plant).ok_or(Step1Error::Singular)?;
    let k_sf = lqr(&a, &b, q, r)?.gain;
    let v = lyap(&(&a - &b * &k_sf), q)?;
    let cvc = v.view((0, 0), (n, n)).clone_owned();
    let kp = (&k_sf * v.columns(0, n)) * cvc.try_inverse().ok_or(Step1Error::Singular)?;
    let eigenpairs = eigenpairs(plant, &kp).ok_or(Step1Error::Singular)?;
    let scale = eigenpairs.iter().map(|e| e.s.norm()).fold(1.0, f64::max);
    let on_axis = eigenpairs.iter().all(|e| e.s.re.abs() <= 1e-8 * scale && e.s.im > 0.0);
    let simple = eigenpairs.windows(2).all(|w| (w[1].s - w[0].s).norm() > 1e-8 * scale);
    let zb = |e: &Eigenpair| -> f64 {
        let z = nalgebra::DVector::from_column_slice(&e.left);
        (z.adjoint() * plant.input.map(C64::from)).norm()
    };
    let a1 = eigenpairs.iter().all(|e| zb(e) > 1e-9 * plant.input.norm());
    let y = DMatrix::from_fn(n, eigenpairs.len(), |i, j| eigenpairs[j].right[i]);
    let a2 = eigenpairs.len() == n && y.svd(false, false).singular_values.min() > 1e-9;
    Ok(PositionFeedback { lqr_gain: k_sf, kp, eigenpairs, on_axis, simple, a1, a2 })
}

/// The eigenpairs with `Im s >= 0` of `M q'' + C q' + (K + B Kp) q = 0`.
pub fn eigenpairs(plant: &LinearPlant, kp: &DMatrix<f64>) -> Option<Vec<Eigenpair>> {
    let n = plant.mass.nrows();
    let stiffness = &plant.stiffness + &plant.input * kp;
    let lu = plant.mass.clone().lu();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&-lu.solve(&stiffness)?);
    a.view_mut((n, n), (n, n)).copy_from(&-lu.solve(&plant.damping)?);
    let mut values: Vec<C64> =
        a.complex_eigenvalues().iter().copied().filter(|s| s.im >= -1e-12 * (1.0 + s.norm())).collect();
    values.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    values.truncate(n);
    let c = |m: &DMatrix<f64>| m.map(C64::from);
    let (mass, damping, stiffness) = (c(&plant.mass), c(&plant.damping), c(&stiffness));
    values
        .into_iter()
        .map(|s| {
            let e = &mass * (s * s) + &damping * s + &stiffness;
            let scale = e.norm().max(f64::MIN_POSITIVE);
            let unit = |v: nalgebra::DVector<C64>| {
                let big = v.iter().copied().max_by(|x, y| x.norm().total_cmp(&y.norm())).unwrap_or(C64::new(1.0, 0.0));
                v.iter().map(|x| x / big).collect::<Vec<_>>()
            };
            Some(Eigenpair { s, right: unit(null_vector(&e, scale)?), left: unit(null_vector(&e.adjoint(), scale)?) })
        })
        .collect()
}
