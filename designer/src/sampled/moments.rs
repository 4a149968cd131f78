//! Second moments of linear recursions driven by white noise.
//!
//! - [`stein`]: the discrete Lyapunov (Stein) equation `Σ = F Σ Fᵀ + Q` for
//!   `ρ(F) < 1`, by Smith's doubling: `Σ = Σ_i F^i Q F^iᵀ` summed in
//!   `O(log(1 / (1 - ρ)))` squarings.
//! - [`second_moment`]: a jump-linear system whose mode (F_i, G_i) is drawn
//!   independently each step with probability p_i:
//!   `Σ = Σ_i p_i (F_i Σ F_iᵀ + G_i W G_iᵀ)`. With the mean `F̄ = Σ p_i F_i`
//!   and `ΔF_i = F_i - F̄` this is exactly
//!   `Σ = F̄ Σ F̄ᵀ + Σ_i p_i ΔF_i Σ ΔF_iᵀ + Q̄`, `Q̄ = Σ p_i G_i W G_iᵀ`: a
//!   Stein equation in F̄ and a small positive remainder, iterated with
//!   F̄'s squarings reused. Both parts are positive maps, so this regular
//!   splitting converges exactly when the system is mean-square stable
//!   (and F̄ is stable), fast when the modes differ little.

use nalgebra::DMatrix;

/// One mode of a jump-linear system.
#[derive(Debug, Clone, Copy)]
pub struct Mode<'a> {
    /// Its probability at each step.
    pub probability: f64,
    /// `z_{k+1} = F z_k + G w_k` in this mode.
    pub f: &'a DMatrix<f64>,
    /// See `f`.
    pub g: &'a DMatrix<f64>,
}

/// The squarings `F^(2^j)` of a stable F, until they vanish.
#[derive(Debug, Clone)]
pub struct Doubling {
    powers: Vec<DMatrix<f64>>,
}

/// At most this many squarings: `ρ^(2^64)` underflows for any `ρ < 1 - 1e-17`.
/// A power of norm below 1e-10 adds less than 1e-20 of Σ: the sum has
/// converged.
const MAX_SQUARINGS: usize = 64;

impl Doubling {
    /// The squarings of `f`, or `None` if they do not vanish (ρ(F) ≥ 1, to
    /// working precision).
    pub fn new(f: &DMatrix<f64>) -> Option<Self> {
        let mut powers = vec![f.clone()];
        while powers.len() < MAX_SQUARINGS {
            let last = &powers[powers.len() - 1];
            let norm = last.norm();
            if !norm.is_finite() {
                return None;
            }
            if norm < 1e-10 {
                return Some(Self { powers });
            }
            let next = last * last;
            powers.push(next);
        }
        None
    }

    /// `Σ = F Σ Fᵀ + Q`.
    pub fn solve(&self, q: &DMatrix<f64>) -> DMatrix<f64> {
        let mut sigma = q.clone();
        for p in &self.powers {
            sigma += p * &sigma * p.transpose();
        }
        (&sigma + sigma.transpose()) / 2.0
    }
}

/// `Σ = F Σ Fᵀ + Q`, or `None` if ρ(F) ≥ 1.
pub fn stein(f: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    Doubling::new(f).map(|d| d.solve(q))
}

/// Iterations of [`second_moment`] before it declares no convergence.
const MAX_ITERATIONS: usize = 5_000;

/// The stationary second moment of the jump-linear system `modes` driven
/// by white noise of covariance `w` (the probabilities sum to 1), or `None`
/// if it is not mean-square stable.
pub fn second_moment(modes: &[Mode], w: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let dim = modes.first()?.f.nrows();
    let zero = || DMatrix::zeros(dim, dim);
    let mean = modes.iter().fold(zero(), |a, m| a + m.f * m.probability);
    let q = modes.iter().fold(zero(), |a, m| a + m.g * w * m.g.transpose() * m.probability);
    let spread: Vec<(f64, DMatrix<f64>)> =
        modes.iter().map(|m| (m.probability, m.f - &mean)).filter(|(_, d)| d.amax() > 0.0).collect();
    let doubling = Doubling::new(&mean)?;
    let mut sigma = doubling.solve(&q);
    if spread.is_empty() {
        return Some(sigma);
    }
    let (mut last_change, mut growing) = (f64::INFINITY, 0);
    for _ in 0..MAX_ITERATIONS {
        let coupling = spread.iter().fold(q.clone(), |a, (p, d)| a + d * &sigma * d.transpose() * *p);
        let next = doubling.solve(&coupling);
        let (change, size) = ((&next - &sigma).norm(), next.norm());
        if !size.is_finite() || size > 1e12 * q.norm().max(f64::MIN_POSITIVE) {
            return None;
        }
        sigma = next;
        // Converged, or down to rounding (the change no longer falls).
        if change <= 1e-13 * size || (change <= 1e-9 * size && change >= last_change) {
            return Some(sigma);
        }
        // The changes of a mean-square unstable system stop falling.
        growing = if change >= last_change { growing + 1 } else { 0 };
        if growing >= 10 {
            return None;
        }
        last_change = change;
    }
    None
}
