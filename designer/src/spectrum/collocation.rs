//! Chebyshev collocation of the infinitesimal generator of a DDE (the
//! TRACE-DDE discretization of Breda, Maset and Vermiglio).
//!
//! The state is the history segment `phi` on `[-tau_max, 0]`, sampled at the
//! `N + 1` Chebyshev extremal nodes `theta_j = tau_max (cos(j pi / N) - 1) / 2`
//! (`theta_0 = 0`, `theta_N = -tau_max`). The generator acts as `phi'` at the
//! nodes `j >= 1`; at `theta = 0` it applies the equation itself,
//! `A0 phi(0) + sum_k A_k phi(-tau_k)`, with `phi(-tau_k)` interpolated. Its
//! eigenvalues converge spectrally to the characteristic roots of smallest
//! modulus.

use nalgebra::DMatrix;

use super::dde::{C64, Dde};
use super::{RETRIES, SpectrumError};
use crate::eigen::faer_eigenvalues;

/// The collocation size N that resolves every root in the disc `|s| <= radius`.
///
/// A root s has the eigenfunction `e^{s theta} v` on `[-tau, 0]`, which is
/// `e^{z x}` on the Chebyshev interval `x in [-1, 1]` with `z = s tau / 2`.
/// Its interpolation error on N + 1 Chebyshev nodes is about
/// `(e |z| / (2 (N + 1)))^(N + 1)` (the Bernstein-ellipse bound with the
/// best ellipse, by Stirling), so N is the smallest size (at least
/// `min_nodes`) that makes this `<= 1e-10` for `|z| = radius tau / 2`: the
/// eigenvalues inside the disc are then accurate far beyond what Newton's
/// method needs to converge to the right root (the role of the a-priori
/// heuristic of Wu and Michiels, 2012). `usize::MAX` when the disc is not
/// finite.
pub fn nodes_for(radius: f64, tau: f64, min_nodes: usize) -> usize {
    let z = 0.5 * radius * tau;
    if !z.is_finite() {
        return usize::MAX;
    }
    let log_error = |n: f64| n * (std::f64::consts::E * z / (2.0 * n)).ln();
    let target = 1e-10_f64.ln();
    // The bound decreases in n beyond n0 = e z / 2 (where it is 1): double
    // the excess until it is small enough, then bisect.
    let n0 = (std::f64::consts::E * z / 2.0).max(1.0);
    if n0 > 1e12 {
        return usize::MAX;
    }
    let mut excess = 1.0;
    while log_error(n0 + excess) > target {
        excess *= 2.0;
    }
    let (mut lo, mut hi) = (0.0, excess);
    while hi - lo > 0.5 {
        let mid = 0.5 * (lo + hi);
        if log_error(n0 + mid) > target { lo = mid } else { hi = mid }
    }
    let n = (n0 + hi).ceil();
    (n as usize).saturating_sub(1).max(min_nodes)
}

/// The eigenvalue solves of one engine call: the first `failures` report
/// non-convergence (injected, for tests of the retry policy).
#[derive(Debug)]
pub(crate) struct Solves {
    failures: usize,
}

impl Solves {
    pub fn new(failures: usize) -> Self {
        Self { failures }
    }

    /// Whether this solve is to fail (and counts it).
    pub fn injected_failure(&mut self) -> bool {
        let fail = self.failures > 0;
        self.failures = self.failures.saturating_sub(1);
        fail
    }
}

/// Which dense solver order [`dense_eigenvalues`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Order {
    /// faer first at every size (the engine): nalgebra's QR iteration stalls
    /// on some small collocation matrices (the paper's pendulum at N = 13
    /// spends 40 ms before giving up), and faer's blocked algorithm wins on
    /// large ones.
    FaerFirst,
    /// As [`approximate_roots`] (the baseline engine).
    Baseline,
}

/// Eigenvalues of the collocation matrix with N intervals, retried with one
/// more node (up to [`RETRIES`] times) when the QR iteration does not
/// converge, which happens for isolated sizes. An ODE's matrix has no size
/// to change: it is retried in another order of its states, a permutation
/// similarity (same eigenvalues, another path for the iteration). Returns
/// them with the size that converged.
pub(crate) fn dense_eigenvalues(
    dde: &Dde,
    n: usize,
    order: Order,
    solves: &mut Solves,
) -> Result<(Vec<C64>, usize), SpectrumError> {
    let ode = dde.tau_max() == 0.0;
    for attempt in 0..=RETRIES {
        if solves.injected_failure() {
            continue;
        }
        let size = if ode { n } else { n + attempt };
        let a = matrix(dde, size);
        let a = if ode && attempt > 0 { rotated(&a, attempt) } else { a };
        let values = match order {
            Order::FaerFirst => faer_eigenvalues(&a).or_else(|| schur_eigenvalues(&a)),
            Order::Baseline => baseline_order(&a),
        };
        if let Some(values) = values {
            return Ok((values, size));
        }
    }
    Err(SpectrumError::NoConvergence(dde.dim() * (n + 1)))
}

/// `P A P^T` for the cyclic shift of the indices by `k`.
fn rotated(a: &DMatrix<f64>, k: usize) -> DMatrix<f64> {
    let d = a.nrows();
    DMatrix::from_fn(d, d, |i, j| a[((i + k) % d, (j + k) % d)])
}

/// Chebyshev extremal nodes on `[-1, 1]`, `x_j = cos(j pi / N)`.
pub(crate) fn nodes(n: usize) -> Vec<f64> {
    (0..=n).map(|j| (j as f64 * std::f64::consts::PI / n as f64).cos()).collect()
}

/// The Chebyshev differentiation matrix on the nodes `x` (Trefethen,
/// *Spectral Methods in MATLAB*, ch. 6), with the diagonal from the
/// negative-sum identity for accuracy.
pub(crate) fn differentiation(x: &[f64]) -> DMatrix<f64> {
    let n = x.len() - 1;
    let c = |j: usize| if j == 0 || j == n { 2.0 } else { 1.0 };
    let sign = |k: usize| if k.is_multiple_of(2) { 1.0 } else { -1.0 };
    let mut d = DMatrix::zeros(n + 1, n + 1);
    for i in 0..=n {
        for j in 0..=n {
            if i != j {
                d[(i, j)] = c(i) / c(j) * sign(i + j) / (x[i] - x[j]);
            }
        }
        d[(i, i)] = -(0..=n).filter(|&j| j != i).map(|j| d[(i, j)]).sum::<f64>();
    }
    d
}

/// Barycentric Lagrange weights of the Chebyshev extremal nodes at the point
/// `t` in `[-1, 1]`: `p(t) = sum_j w_j p(x_j)` for every polynomial of degree `N`.
pub(crate) fn interpolation_row(x: &[f64], t: f64) -> Vec<f64> {
    let n = x.len() - 1;
    if let Some(j) = x.iter().position(|&xj| (xj - t).abs() < 1e-15) {
        let mut row = vec![0.0; n + 1];
        row[j] = 1.0;
        return row;
    }
    let weight = |j: usize| (if j.is_multiple_of(2) { 1.0 } else { -1.0 }) * if j == 0 || j == n { 0.5 } else { 1.0 };
    let terms: Vec<f64> = (0..=n).map(|j| weight(j) / (t - x[j])).collect();
    let total: f64 = terms.iter().sum();
    terms.iter().map(|v| v / total).collect()
}

/// The collocation matrix `A_N` of size `d (N + 1)`.
pub fn generator_matrix(dde: &Dde, n: usize) -> DMatrix<f64> {
    let d = dde.dim();
    let tau = dde.tau_max();
    let x = nodes(n);
    let diff = differentiation(&x) * (2.0 / tau);
    let mut a = DMatrix::zeros(d * (n + 1), d * (n + 1));
    a.view_mut((0, 0), (d, d)).copy_from(&dde.a0);
    for (tau_k, a_k) in &dde.delayed {
        let row = interpolation_row(&x, 2.0 * (-tau_k) / tau + 1.0);
        for (j, w) in row.iter().enumerate().filter(|(_, w)| **w != 0.0) {
            let mut block = a.view_mut((0, d * j), (d, d));
            block += a_k * *w;
        }
    }
    for i in 1..=n {
        for j in 0..=n {
            for r in 0..d {
                a[(d * i + r, d * j + r)] = diff[(i, j)];
            }
        }
    }
    a
}

/// Eigenvalues of the collocation matrix with `N` intervals (for an ODE, of
/// `A0 + sum_k A_k`), as the baseline engine computes them: nalgebra's
/// Schur form first below size 200, faer's above. `None` if the QR
/// iteration does not converge.
pub fn approximate_roots(dde: &Dde, n: usize) -> Option<Vec<C64>> {
    baseline_order(&matrix(dde, n))
}

fn baseline_order(a: &DMatrix<f64>) -> Option<Vec<C64>> {
    if a.nrows() >= 200 {
        faer_eigenvalues(a).or_else(|| schur_eigenvalues(a))
    } else {
        schur_eigenvalues(a).or_else(|| faer_eigenvalues(a))
    }
}

fn matrix(dde: &Dde, n: usize) -> DMatrix<f64> {
    if dde.tau_max() == 0.0 {
        dde.delayed.iter().fold(dde.a0.clone(), |acc, (_, a)| acc + a)
    } else {
        generator_matrix(dde, n)
    }
}

/// Eigenvalues by nalgebra's Schur form, the fallback.
fn schur_eigenvalues(a: &DMatrix<f64>) -> Option<Vec<C64>> {
    let size = a.nrows();
    // nalgebra's QR iteration occasionally stalls (seen on collocation
    // matrices of the paper's pendulum). A looser deflation threshold, or a
    // diagonal similarity `S A S^-1` (same eigenvalues, another iteration
    // path), gets it through; every eigenvalue is refined on the exact
    // equation afterwards, so neither costs accuracy.
    for attempt in 0..4 {
        let scaled = if attempt == 0 {
            a.clone()
        } else {
            let w = |i: usize| 1.0 + 0.1 * attempt as f64 * ((i * 7919 % 13) as f64 / 13.0);
            DMatrix::from_fn(size, size, |i, j| a[(i, j)] * w(i) / w(j))
        };
        for eps in [f64::EPSILON, 1e-14, 1e-13] {
            if let Some(schur) = nalgebra::linalg::Schur::try_new(scaled.clone(), eps, 1000 * size.max(10)) {
                return Some(schur.complex_eigenvalues().iter().copied().collect());
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faer_and_schur_agree_on_a_collocation_matrix() {
        let dde = Dde {
            a0: nalgebra::dmatrix![0.0, 1.0; -6.0, 0.0],
            delayed: vec![(0.8, nalgebra::dmatrix![0.0, 0.0; 3.0, 0.0])],
        };
        let a = generator_matrix(&dde, 30);
        // The eigenvalues that approximate roots (small modulus) are well
        // conditioned; the far ones of this non-normal matrix are not.
        let (f, s) = (faer_eigenvalues(&a).unwrap(), schur_eigenvalues(&a).unwrap());
        let near = f.iter().filter(|v| v.norm() < 20.0);
        assert!(near.clone().count() >= 6);
        let worst = near
            .map(|x| s.iter().map(|y| (x - y).norm()).fold(f64::INFINITY, f64::min) / (1.0 + x.norm()))
            .fold(0.0, f64::max);
        assert!(worst < 1e-8, "{worst}");
    }

    #[test]
    fn differentiation_is_exact_on_polynomials() {
        let x = nodes(8);
        let d = differentiation(&x);
        let p: Vec<f64> = x.iter().map(|t| t.powi(5) - 2.0 * t * t).collect();
        for (i, t) in x.iter().enumerate() {
            let dp: f64 = (0..x.len()).map(|j| d[(i, j)] * p[j]).sum();
            assert!((dp - (5.0 * t.powi(4) - 4.0 * t)).abs() < 1e-11, "{dp}");
        }
    }

    #[test]
    fn interpolation_is_exact_on_polynomials() {
        let x = nodes(6);
        let row = interpolation_row(&x, 0.3);
        let v: f64 = row.iter().zip(&x).map(|(w, t)| w * t.powi(6)).sum();
        assert!((v - 0.3_f64.powi(6)).abs() < 1e-14);
    }
}
