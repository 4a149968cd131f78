//! The linearized plant over one tick under a zero-order hold whose value
//! switches a latency `L` into the tick: the matrix exponential of Van
//! Loan's block form `[[A, B], [0, 0]]`, whose upper right block at time t
//! is `Γ(t) = ∫_0^t e^{As} ds B`.

use models::LinearPlant;
use nalgebra::DMatrix;

use super::SampledError;
use crate::under::step1::first_order_plant;

/// `x_{k+1} = Φ x_k + Γ_e u⁻ + Γ_l u_k` over one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Hold {
    /// Φ = e^{Ah}, 2n x 2n.
    pub phi: DMatrix<f64>,
    /// Γ_e = e^{A(h-L)} Γ(L): the input held from the last tick, on `[0, L)`.
    pub early: DMatrix<f64>,
    /// Γ_l = Γ(h - L): the new command, on `[L, h)`.
    pub late: DMatrix<f64>,
}

impl Hold {
    /// `plant` over a tick of `h` s with the command switching at `latency_s`.
    pub fn new(plant: &LinearPlant, h: f64, latency_s: f64) -> Result<Self, SampledError> {
        let (n, m) = (plant.dof(), plant.inputs());
        let (a, b) = first_order_plant(plant).ok_or(SampledError::SingularMass)?;
        let mut block = DMatrix::zeros(2 * n + m, 2 * n + m);
        block.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&a);
        block.view_mut((0, 2 * n), (2 * n, m)).copy_from(&b);
        let flow = |t: f64| {
            let e = (&block * t).exp();
            (e.view((0, 0), (2 * n, 2 * n)).into_owned(), e.view((0, 2 * n), (2 * n, m)).into_owned())
        };
        let (phi, _) = flow(h);
        let (phi_late, late) = flow(h - latency_s);
        let early = if latency_s > 0.0 { phi_late * flow(latency_s).1 } else { DMatrix::zeros(2 * n, m) };
        Ok(Self { phi, early, late })
    }
}
