//! Linear retarded delay-differential equations and their characteristic
//! matrices.

use nalgebra::{Complex, DMatrix};

/// Complex double.
pub type C64 = Complex<f64>;

/// `x'(t) = A0 x(t) + sum_k A_k x(t - tau_k)`, with every `tau_k >= 0`.
///
/// Its characteristic matrix is `Delta(s) = s I - A0 - sum_k A_k e^{-s tau_k}`;
/// the characteristic roots are the `s` where `Delta(s)` is singular.
#[derive(Debug, Clone, PartialEq)]
pub struct Dde {
    /// A0, d x d.
    pub a0: DMatrix<f64>,
    /// The delayed terms `(tau_k, A_k)`.
    pub delayed: Vec<(f64, DMatrix<f64>)>,
}

impl Dde {
    /// State dimension d.
    pub fn dim(&self) -> usize {
        self.a0.nrows()
    }

    /// The largest delay (0 for an ODE).
    pub fn tau_max(&self) -> f64 {
        self.delayed.iter().map(|(t, _)| *t).fold(0.0, f64::max)
    }

    /// `Delta(s)` and `Delta'(s) = I + sum_k tau_k A_k e^{-s tau_k}`.
    pub fn characteristic(&self, s: C64) -> (DMatrix<C64>, DMatrix<C64>) {
        let d = self.dim();
        let mut delta = DMatrix::<C64>::from_diagonal_element(d, d, s);
        let mut slope = DMatrix::<C64>::identity(d, d);
        delta -= self.a0.map(C64::from);
        for (tau, a) in &self.delayed {
            let e = (-s * *tau).exp();
            delta -= a.map(|v| C64::from(v) * e);
            slope += a.map(|v| C64::from(v) * e * *tau);
        }
        (delta, slope)
    }

    /// A radius that encloses every characteristic root with real part `>= r`.
    ///
    /// If `Delta(s) v = 0` with `|v| = 1`, then
    /// `|s| <= |A0| + sum_k |A_k| e^{-r tau_k}` (spectral norms).
    pub fn root_radius(&self, r: f64) -> f64 {
        let norm = |m: &DMatrix<f64>| m.clone().svd(false, false).singular_values.max();
        self.delayed.iter().fold(norm(&self.a0), |acc, (tau, a)| acc + norm(a) * (-r * tau).exp())
    }
}
