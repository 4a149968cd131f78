//! Modal decoupling of `M q'' + C q' + K q = B u` (§3.1, Eqs. 2-5 and 15).

use models::LinearPlant;
use nalgebra::DMatrix;

/// The modal coordinates `q = T y` of a plant (Eq. 3).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalDecomposition {
    /// T, whose columns are the mass-normalized mode shapes (Eq. 49's layout).
    pub modal_matrix: DMatrix<f64>,
    /// `m_j` of `T^T M T = diag(m_j)` (all 1: mass-normalized).
    pub masses: Vec<f64>,
    /// `k_j` of `T^T K T = diag(k_j)` (Eq. 2).
    pub stiffnesses: Vec<f64>,
    /// `c_j` of `T^T C T = diag(c_j)` (Eq. 15).
    pub dampings: Vec<f64>,
}

/// Why a plant cannot be decoupled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalError {
    /// M is not symmetric positive definite.
    #[error("the mass matrix is not symmetric positive definite")]
    MassNotPositiveDefinite,
    /// C is not diagonalized by the modes (Remark 1 needs proportional damping).
    #[error(
        "the damping is not proportional: T^T C T has off-diagonal entry {value:.3e} at ({row}, {col}) (Remark 1 needs C diagonalized by the modes)"
    )]
    NotProportionallyDamped {
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
        /// Its value.
        value: f64,
    },
}

/// Solves the generalized symmetric eigenproblem `K t = k M t` by Cholesky
/// (`M = L L^T`, `L^-1 K L^-T = V diag(k) V^T`, `T = L^-T V`), modes in
/// ascending `|k_j / m_j|` (the paper's numbering in §4.1). The sign of each
/// mode makes its first non-zero entry negative, which reproduces Eq. (49).
pub fn decouple(plant: &LinearPlant) -> Result<ModalDecomposition, ModalError> {
    let n = plant.mass.nrows();
    let chol = plant.mass.clone().cholesky().ok_or(ModalError::MassNotPositiveDefinite)?;
    let l_inv = chol.l().try_inverse().ok_or(ModalError::MassNotPositiveDefinite)?;
    let s = &l_inv * &plant.stiffness * l_inv.transpose();
    let s = (&s + s.transpose()) * 0.5;
    let eig = s.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].abs().total_cmp(&eig.eigenvalues[b].abs()));
    let raw = l_inv.transpose() * &eig.eigenvectors;
    let mut t = DMatrix::zeros(n, n);
    for (new, &old) in order.iter().enumerate() {
        let mut col = raw.column(old).clone_owned();
        let first = col.iter().copied().find(|v| v.abs() > 1e-12 * col.amax()).unwrap_or(0.0);
        if first > 0.0 {
            col = -col;
        }
        t.set_column(new, &col);
    }
    let diag = |m: &DMatrix<f64>| -> (DMatrix<f64>, Vec<f64>) {
        let d = t.transpose() * m * &t;
        let v = d.diagonal().iter().copied().collect();
        (d, v)
    };
    let (_, masses) = diag(&plant.mass);
    let (_, stiffnesses) = diag(&plant.stiffness);
    let (cm, dampings) = diag(&plant.damping);
    let scale = cm.amax().max(f64::MIN_POSITIVE);
    for row in 0..n {
        for col in 0..n {
            if row != col && cm[(row, col)].abs() > 1e-9 * scale {
                return Err(ModalError::NotProportionallyDamped { row, col, value: cm[(row, col)] });
            }
        }
    }
    Ok(ModalDecomposition { modal_matrix: t, masses, stiffnesses, dampings })
}
