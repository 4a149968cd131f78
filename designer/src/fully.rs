//! PDP design for fully actuated plants (§3.1, Eqs. 2-13; Remark 1).
//!
//! The plant is decoupled into modes (Eq. 5), each mode gets its gains
//! (given, or the fastest-decay gains of [`fastest_decay_gains`]), and the
//! modal law is mapped back to physical coordinates (Eqs. 12-13):
//! `u = Kp q(t) + Kdp q(t - tau)` with
//! `Kp = B^-1 T^-T diag(kp_j) T^-1`, `Kdp = B^-1 T^-T diag(kdp_j) T^-1`.
//! (The paper's Eq. (13) writes `[k_d1, ..., k_dn]` for `Kp`: it means
//! `diag[k_p1, ..., k_pn]`.)

use models::LinearPlant;
use nalgebra::DMatrix;

use crate::closed_loop::DelayedSecondOrder;
use crate::modal::{ModalDecomposition, ModalError, decouple};
use crate::mode::{ModalEquation, fastest_decay_gains};
use crate::spectrum::{SpectrumError, SpectrumOptions, rightmost};

/// Modal gains for every mode, or a request to choose them.
#[derive(Debug, Clone, PartialEq)]
pub enum ModalGains {
    /// Given `kp_j`, `kdp_j` (one per mode, in the modal order).
    Given {
        /// Position gains kp_j.
        kp: Vec<f64>,
        /// Delayed position gains kdp_j.
        kdp: Vec<f64>,
    },
    /// The fastest-decay gains of each mode.
    FastestDecay,
}

/// One designed mode.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeDesign {
    /// The mode and its gains.
    pub equation: ModalEquation,
    /// Asymptotically stable, by the spectrum (no root with Re >= 0).
    pub stable: bool,
    /// Lemma 1's verdict (undamped modes only).
    pub lemma1_stable: Option<bool>,
    /// The mode's spectral abscissa.
    pub abscissa: f64,
}

/// A fully actuated PDP design.
#[derive(Debug, Clone, PartialEq)]
pub struct FullyActuatedDesign {
    /// The modal decomposition.
    pub modal: ModalDecomposition,
    /// The designed modes.
    pub modes: Vec<ModeDesign>,
    /// Kp in §3.1's convention `u = Kp q + Kdp q(t - tau)` (Eq. 13).
    pub kp: DMatrix<f64>,
    /// Kdp in §3.1's convention (Eq. 13).
    pub kdp: DMatrix<f64>,
    /// tau, s.
    pub tau: f64,
    /// Spectral abscissa of the whole closed loop (computed on the coupled
    /// plant, not from the modes).
    pub abscissa: f64,
}

impl FullyActuatedDesign {
    /// The canonical law `u = -P q - D q(t - tau)`: `P = -Kp`, `D = -Kdp`.
    pub fn canonical(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (-&self.kp, -&self.kdp)
    }
}

/// Why a fully actuated design failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FullyActuatedError {
    /// B is not square and invertible.
    #[error(
        "the input matrix B ({rows} x {cols}) has rank {rank} < {rows}: the plant is not fully actuated (§3.1 needs B invertible; use `pdp-design under`)"
    )]
    NotFullyActuated {
        /// Rows of B (n).
        rows: usize,
        /// Columns of B (m).
        cols: usize,
        /// Numerical rank of B.
        rank: usize,
    },
    /// Wrong number of modal gains.
    #[error("{what} has {given} values but the plant has {modes} modes")]
    GainCount {
        /// Which list.
        what: &'static str,
        /// How many were given.
        given: usize,
        /// How many modes there are.
        modes: usize,
    },
    /// The delay is not positive and finite.
    #[error("tau must be a finite delay > 0, got {0}")]
    BadDelay(f64),
    /// Modal decoupling failed.
    #[error(transparent)]
    Modal(#[from] ModalError),
    /// The spectrum could not be computed.
    #[error(transparent)]
    Spectrum(#[from] SpectrumError),
}

/// Designs PDP feedback for a fully actuated plant (§3.1).
pub fn design_fully(
    plant: &LinearPlant,
    tau: f64,
    gains: &ModalGains,
    options: &SpectrumOptions,
) -> Result<FullyActuatedDesign, FullyActuatedError> {
    if !(tau.is_finite() && tau > 0.0) {
        return Err(FullyActuatedError::BadDelay(tau));
    }
    let (n, m) = plant.input.shape();
    let rank = plant.input.clone().svd(false, false).rank(1e-10 * plant.input.amax());
    if n != m || rank < n {
        return Err(FullyActuatedError::NotFullyActuated { rows: n, cols: m, rank });
    }
    let modal = decouple(plant)?;
    let (kp, kdp): (Vec<f64>, Vec<f64>) = match gains {
        ModalGains::Given { kp, kdp } => {
            for (what, v) in [("--modal-kp", kp), ("--modal-kdp", kdp)] {
                if v.len() != n {
                    return Err(FullyActuatedError::GainCount { what, given: v.len(), modes: n });
                }
            }
            (kp.clone(), kdp.clone())
        }
        ModalGains::FastestDecay => (0..n)
            .map(|j| {
                let (kp, kdp, _) = fastest_decay_gains(modal.masses[j], modal.dampings[j], modal.stiffnesses[j], tau);
                (kp, kdp)
            })
            .unzip(),
    };
    let mut modes = Vec::with_capacity(n);
    for j in 0..n {
        let equation = ModalEquation {
            mass: modal.masses[j],
            damping: modal.dampings[j],
            stiffness: modal.stiffnesses[j],
            kp: kp[j],
            kdp: kdp[j],
            tau,
        };
        // The rightmost roots decide both: any root with Re >= 0 is among them.
        let rightmost = equation.rightmost(0.0, options)?;
        let (abscissa, stable) = (rightmost.abscissa(), rightmost.unstable_count() == 0);
        modes.push(ModeDesign { equation, stable, lemma1_stable: equation.lemma1_stable(), abscissa });
    }
    let physical = |g: &[f64]| {
        physical_gain(&plant.input, &modal.modal_matrix, g).ok_or(FullyActuatedError::NotFullyActuated {
            rows: n,
            cols: m,
            rank,
        })
    };
    let (kp, kdp) = (physical(&kp)?, physical(&kdp)?);
    let loop_ = DelayedSecondOrder::pdp(plant, &-&kp, &-&kdp, tau);
    let abscissa = rightmost(&loop_, 0.0, options)?.abscissa();
    Ok(FullyActuatedDesign { modal, modes, kp, kdp, tau, abscissa })
}

/// `B^-1 T^-T diag(g) T^-1` (Eqs. 12-13).
fn physical_gain(b: &DMatrix<f64>, t: &DMatrix<f64>, g: &[f64]) -> Option<DMatrix<f64>> {
    let t_inv = t.clone().try_inverse()?;
    let b_inv = b.clone().try_inverse()?;
    let diag = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(g));
    Some(b_inv * t_inv.transpose() * diag * t_inv)
}
