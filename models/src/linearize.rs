//! Linearization of a [`Plant`] at the upright equilibrium `q = q' = 0`,
//! `u = 0` (the paper's Eqs. 47-48 and 55-56), computed from the same model
//! functions the simulator integrates.

use nalgebra::DMatrix;

use crate::Plant;

/// A linear plant `M q'' + C q' + K q = B u` (Eqs. 47, 55 before multiplying
/// by `M⁻¹`): what the designer works on.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPlant {
    /// `M`, n x n (`M_uu` of Eq. 48).
    pub mass: DMatrix<f64>,
    /// `C`, n x n (zero for the paper's mechanisms).
    pub damping: DMatrix<f64>,
    /// `K`, n x n (`K_uu` of Eq. 48; `M_uu K̃_uu` of Eq. 56).
    pub stiffness: DMatrix<f64>,
    /// `B`, n x m (`I` for Eq. 47; `M_uu B̃_uu` of Eq. 56).
    pub input: DMatrix<f64>,
}

impl LinearPlant {
    /// Number of degrees of freedom n.
    pub fn dof(&self) -> usize {
        self.mass.nrows()
    }

    /// Number of inputs m.
    pub fn inputs(&self) -> usize {
        self.input.ncols()
    }
}

/// Step of the central differences, in the units of `q` and `q'` (radians
/// and rad/s for the mechanisms). With one Richardson step the truncation
/// error is about `h⁴ f⁽⁵⁾ / 480`, ~1e-15 relative for the mechanisms'
/// `sin`; rounding stays near machine precision since `p(0, 0) = 0`.
pub const DIFFERENCE_STEP: f64 = 1e-3;

impl Plant {
    /// Linearizes `M(q) q'' + p(q, q') = B(q) u` at `q = q' = 0`, `u = 0`
    /// (Eq. 47 from Eqs. 45-46; Eq. 55 times `M_uu` from Eq. 54):
    /// `M = M(0)`, `C = ∂p/∂q'(0, 0)`, `K = ∂p/∂q(0, 0)`, `B = B(0)`
    /// (`∂[B(q) u]/∂q` vanishes at `u = 0`).
    ///
    /// For the mechanisms the derivatives are taken numerically from
    /// [`Plant::bias`] by central differences with one Richardson
    /// extrapolation ([`numerical_jacobians`]; error ~h⁴, ~1e-13 relative or
    /// better), so the designer sees exactly the model the simulator
    /// integrates. For a linear plant, whose `p` is `C q' + K q` by
    /// construction, the stored matrices are returned exactly (no rounding,
    /// symmetry of `K` kept); they agree with [`numerical_jacobians`] to
    /// rounding (tested).
    pub fn linearize(&self) -> LinearPlant {
        match self {
            Plant::Linear(l) => LinearPlant {
                mass: l.mass().clone(),
                damping: l.damping().clone(),
                stiffness: l.stiffness().clone(),
                input: l.input().clone(),
            },
            Plant::Manipulator(_) | Plant::DipCart(_) => numerical_jacobians(self),
        }
    }
}

/// Linearizes `plant` at `q = q' = 0`, `u = 0` by differentiating
/// [`Plant::bias`] numerically: central differences `D(h) = [p(+h) - p(-h)] / 2h`
/// extrapolated as `(4 D(h/2) - D(h)) / 3` (Richardson, error ~h⁴) with
/// `h` = [`DIFFERENCE_STEP`]; `M` and `B` are [`Plant::mass_matrix`] and
/// [`Plant::input_matrix`] at `q = 0`.
pub fn numerical_jacobians(plant: &Plant) -> LinearPlant {
    let (n, m) = (plant.dof(), plant.inputs());
    let zero = vec![0.0; n];
    let mut buf = vec![0.0; n * n.max(m)];
    plant.mass_matrix(&zero, &mut buf);
    let mass = DMatrix::from_row_slice(n, n, &buf[..n * n]);
    plant.input_matrix(&zero, &mut buf);
    let input = DMatrix::from_row_slice(n, m, &buf[..n * m]);
    let stiffness = jacobian(n, |x, out| plant.bias(x, &zero, out));
    let damping = jacobian(n, |x, out| plant.bias(&zero, x, out));
    LinearPlant { mass, damping, stiffness, input }
}

/// `∂f/∂x` at `x = 0` for `f: Rⁿ → Rⁿ`, by Richardson-extrapolated central
/// differences.
fn jacobian(n: usize, f: impl Fn(&[f64], &mut [f64])) -> DMatrix<f64> {
    let mut x = vec![0.0; n];
    let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
    let mut central = |x: &mut [f64], j: usize, h: f64, out: &mut [f64]| {
        x[j] = h;
        f(x, &mut plus);
        x[j] = -h;
        f(x, &mut minus);
        x[j] = 0.0;
        for i in 0..n {
            out[i] = (plus[i] - minus[i]) / (2.0 * h);
        }
    };
    let (mut coarse, mut fine) = (vec![0.0; n], vec![0.0; n]);
    let mut jac = DMatrix::zeros(n, n);
    for j in 0..n {
        central(&mut x, j, DIFFERENCE_STEP, &mut coarse);
        central(&mut x, j, DIFFERENCE_STEP / 2.0, &mut fine);
        for i in 0..n {
            jac[(i, j)] = (4.0 * fine[i] - coarse[i]) / 3.0;
        }
    }
    jac
}
