//! Eigenvalues of the collocation operator near a real shift sigma, by
//! Arnoldi's method on `(A_N - sigma I)^-1`, whose largest eigenvalues
//! `1 / (lambda - sigma)` belong to the eigenvalues `lambda` nearest sigma.
//!
//! The inverse is never formed. With the state `y = (y_0, y_1, ..., y_N)`
//! at the collocation nodes (`y_0` at `theta = 0`; see [`super::collocation`]),
//! the rows `i >= 1` of `(A_N - sigma I) y = x` read
//! `D_r0 y_0 + (D_rr - sigma I) Y_r = X_r` (the differentiation matrix
//! split at node 0), so `Y_r = G X_r - g y_0` with `G = (D_rr - sigma I)^-1`
//! (N x N) and `g = G D_r0`; row 0 then reads
//! `(A0 + sum_k A_k e_k(sigma) - sigma I) y_0 = x_0 - sum_k A_k (w_k . G X_r)`,
//! where `w_k` interpolates at `-tau_k` and `e_k(sigma) = w_k0 - w_k . g`
//! is the collocation value of `e^{-sigma tau_k}`. One application costs one
//! solve with that d x d matrix (factored once) and O(N^2 d) work.

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};
use nalgebra::{DMatrix, DVector};

use super::RETRIES;
use super::collocation::{Solves, differentiation, interpolation_row, nodes};
use super::dde::{C64, Dde};

/// `(A_N - sigma I)^-1`, scaled by `scale`.
#[derive(Debug)]
struct ShiftInvert {
    d: usize,
    n: usize,
    /// `G^T` (N x N).
    g_t: Mat<f64>,
    /// `g = G D_r0`.
    g: Vec<f64>,
    /// Per delay: the interpolation weights on nodes `1..=N`, and `A_k`.
    taps: Vec<(Mat<f64>, Mat<f64>)>,
    /// LU of `A0 + sum_k A_k e_k(sigma) - sigma I`.
    lu: faer::linalg::solvers::PartialPivLu<f64>,
    sigma: f64,
    scale: f64,
}

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

impl ShiftInvert {
    /// `None` when `A_N - sigma I` is singular to working precision.
    fn new(dde: &Dde, n: usize, sigma: f64, scale: f64) -> Option<Self> {
        let d = dde.dim();
        let tau = dde.tau_max();
        let x = nodes(n);
        let diff = differentiation(&x) * (2.0 / tau);
        let shifted = DMatrix::from_fn(n, n, |i, j| diff[(i + 1, j + 1)] - if i == j { sigma } else { 0.0 });
        let g = shifted.try_inverse()?;
        let g0: Vec<f64> = (0..n).map(|i| (0..n).map(|j| g[(i, j)] * diff[(j + 1, 0)]).sum()).collect();
        let mut block = &dde.a0 - DMatrix::identity(d, d) * sigma;
        let mut taps = Vec::with_capacity(dde.delayed.len());
        for (tau_k, a_k) in &dde.delayed {
            let w = interpolation_row(&x, 2.0 * (-tau_k) / tau + 1.0);
            let e_k = w[0] - (0..n).map(|j| w[j + 1] * g0[j]).sum::<f64>();
            block += a_k * e_k;
            taps.push((Mat::from_fn(n, 1, |j, _| w[j + 1]), to_faer(a_k)));
        }
        let block = to_faer(&block);
        let lu = block.partial_piv_lu();
        // A singular block shows as a non-finite solve.
        let probe = lu.solve(Mat::<f64>::from_fn(d, 1, |i, _| 1.0 + i as f64));
        let finite = (0..d).all(|i| probe[(i, 0)].is_finite());
        finite.then(|| Self { d, n, g_t: to_faer(&g.transpose()), g: g0, taps, lu, sigma, scale })
    }

    /// The operator's size `d (N + 1)`.
    fn nrows(&self) -> usize {
        self.d * (self.n + 1)
    }

    /// `out = scale (A_N - sigma I)^-1 rhs`.
    fn apply_column(&self, out: &mut [f64], rhs: &[f64]) {
        let (d, n) = (self.d, self.n);
        let x_r = MatRef::from_column_major_slice(&rhs[d..], d, n);
        let t = x_r * self.g_t.as_ref();
        let mut r0 = Mat::from_fn(d, 1, |i, _| rhs[i]);
        for (w, a) in &self.taps {
            r0 -= a * (&t * w);
        }
        self.lu.solve_in_place(r0.as_mut());
        for i in 0..d {
            out[i] = self.scale * r0[(i, 0)];
        }
        for j in 0..n {
            for i in 0..d {
                out[d * (j + 1) + i] = self.scale * (t[(i, j)] - self.g[j] * r0[(i, 0)]);
            }
        }
    }
}

/// An eigenvalue of the collocation operator and the first `n` components
/// of its eigenvector at `theta = 0`.
pub(crate) type Ritz = (C64, DVector<C64>);

/// Every eigenvalue `lambda` of `A_N` with `|lambda - sigma| <= radius`
/// (and the converged ones beyond), with its vector's first `n` components
/// at `theta = 0`; `None` when `sigma` is an eigenvalue or the iteration
/// does not converge within its basis (at most `4 count + 200` vectors, and
/// never a third of the operator's size: the dense solver is then the
/// better tool). An injected failure is retried from another start vector
/// (up to [`RETRIES`] times).
///
/// Arnoldi's method with full reorthogonalization on the scaled inverse
/// `radius (A_N - sigma I)^-1`, whose eigenvalues `theta = radius /
/// (lambda - sigma)` have `|theta| >= 1` exactly inside the disc. Its Ritz
/// values converge from the outside of that spectrum inwards, so the basis
/// grows (from `count` vectors and an eighth, by an eighth at a time) until
/// every Ritz value inside the disc has converged (residual `<= 1e-10
/// |theta|`), their number has not grown over the last 16 vectors, and the
/// basis holds at least 16 vectors more than them: the iteration has
/// reached beyond the disc.
pub(crate) fn eigenvalues_near(
    dde: &Dde,
    n_nodes: usize,
    n: usize,
    sigma: f64,
    radius: f64,
    count: usize,
    solves: &mut Solves,
) -> Option<Vec<Ritz>> {
    let op = ShiftInvert::new(dde, n_nodes, sigma, radius)?;
    // A full basis is no accident of the start vector: only an injected
    // failure is retried here; the engine falls back to the dense solver.
    let attempt = (0..=RETRIES).find(|_| !solves.injected_failure())?;
    arnoldi(&op, n, count, attempt)
}

/// One Arnoldi run of [`eigenvalues_near`]; `attempt` varies the start vector.
fn arnoldi(op: &ShiftInvert, n: usize, count: usize, attempt: usize) -> Option<Vec<Ritz>> {
    let (sigma, radius) = (op.sigma, op.scale);
    let size = op.nrows();
    let max_basis = (4 * count + 200).min(size / 3);
    let mut basis = Mat::<f64>::zeros(size, max_basis + 1);
    let mut hessenberg = Mat::<f64>::zeros(max_basis + 1, max_basis);
    // A deterministic start vector with every component non-zero.
    let start: Vec<f64> = (0..size).map(|i| 1.0 + 0.5 * (((i + 31 * attempt) * 7919 % 101) as f64 / 101.0)).collect();
    let norm = start.iter().map(|x| x * x).sum::<f64>().sqrt();
    for (i, x) in start.iter().enumerate() {
        basis[(i, 0)] = x / norm;
    }
    let (mut next_check, mut previous) = ((count + count / 8).max(16).min(max_basis), usize::MAX);
    let mut w = vec![0.0; size];
    for j in 0..max_basis {
        let column: Vec<f64> = (0..size).map(|i| basis[(i, j)]).collect();
        op.apply_column(&mut w, &column);
        let mut w_col = Mat::from_fn(size, 1, |i, _| w[i]);
        // Classical Gram-Schmidt, repeated when it cancelled much of the
        // vector (Daniel, Gragg, Kaufman and Stewart): orthogonal to rounding.
        let mut beta = w_col.norm_l2();
        for _ in 0..3 {
            let known = basis.get(.., ..j + 1);
            let coeffs = known.transpose() * &w_col;
            w_col -= known * &coeffs;
            for i in 0..=j {
                hessenberg[(i, j)] += coeffs[(i, 0)];
            }
            let before = beta;
            beta = w_col.norm_l2();
            if beta > 0.7 * before {
                break;
            }
        }
        hessenberg[(j + 1, j)] = beta;
        let m = j + 1;
        let column_norm = (0..=m).map(|i| hessenberg[(i, j)].powi(2)).sum::<f64>().sqrt();
        let breakdown = beta <= 1e-14 * column_norm;
        if !breakdown {
            for i in 0..size {
                basis[(i, j + 1)] = w_col[(i, 0)] / beta;
            }
        }
        if m != next_check && !breakdown {
            continue;
        }
        let ritz = ritz_pairs(hessenberg.get(..m, ..m), if breakdown { 0.0 } else { beta })?;
        let inside: Vec<&RitzPair> = ritz.iter().filter(|r| r.theta.norm() >= 1.0).collect();
        let converged = inside.iter().all(|r| r.residual <= TOLERANCE * r.theta.norm());
        if breakdown || (converged && inside.len() == previous && m >= inside.len() + 16) {
            let front = basis.get(..n, ..m);
            let values = ritz
                .into_iter()
                .filter(|r| r.residual <= TOLERANCE * r.theta.norm())
                .map(|r| {
                    let (re, im) = (front * &r.y_re, front * &r.y_im);
                    let v = DVector::from_fn(n, |i, _| C64::new(re[(i, 0)], im[(i, 0)]));
                    (C64::new(sigma, 0.0) + radius / r.theta, v)
                })
                .collect();
            return Some(values);
        }
        previous = if converged { inside.len() } else { usize::MAX };
        // Once converged, a short step confirms that no more appear.
        next_check = (m + if converged { 16 } else { (m / 8).max(16) }).min(max_basis);
    }
    None
}

/// Ritz residuals accepted as converged, relative to `|theta|`.
const TOLERANCE: f64 = 1e-10;

/// A Ritz value of the Hessenberg matrix, its residual
/// `beta |e_m^T y| / |y|`, and its vector (real and imaginary parts).
struct RitzPair {
    theta: C64,
    residual: f64,
    y_re: Mat<f64>,
    y_im: Mat<f64>,
}

fn ritz_pairs(h: MatRef<'_, f64>, beta: f64) -> Option<Vec<RitzPair>> {
    let m = h.nrows();
    let evd = h.to_owned().eigen().ok()?;
    let (values, vectors) = (evd.S(), evd.U());
    let pairs = (0..m)
        .map(|j| {
            let norm = (0..m).map(|i| vectors[(i, j)].norm_sqr()).sum::<f64>().sqrt().max(f64::MIN_POSITIVE);
            let theta = C64::new(values[j].re, values[j].im);
            let last = vectors[(m - 1, j)];
            RitzPair {
                theta,
                residual: beta * (last.re.hypot(last.im)) / norm,
                y_re: Mat::from_fn(m, 1, |i, _| vectors[(i, j)].re / norm),
                y_im: Mat::from_fn(m, 1, |i, _| vectors[(i, j)].im / norm),
            }
        })
        .collect::<Vec<_>>();
    pairs.iter().all(|p| p.theta.re.is_finite() && p.theta.im.is_finite()).then_some(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::collocation::generator_matrix;

    #[test]
    fn shift_invert_inverts_the_shifted_collocation_matrix() {
        // Two delays, a non-symmetric A0.
        let dde = Dde {
            a0: nalgebra::dmatrix![0.3, 1.0, 0.0; -2.0, -0.1, 0.5; 0.2, 0.0, -1.0],
            delayed: vec![
                (0.8, nalgebra::dmatrix![0.0, 0.0, 0.1; 0.7, 0.0, 0.0; 0.0, -0.4, 0.0]),
                (0.3, nalgebra::dmatrix![0.2, 0.0, 0.0; 0.0, 0.0, 0.0; 0.0, 0.0, 0.3]),
            ],
        };
        let (n, sigma, scale) = (9, 0.37, 2.5);
        let op = ShiftInvert::new(&dde, n, sigma, scale).expect("not singular");
        let size = op.nrows();
        let a = generator_matrix(&dde, n) - DMatrix::identity(size, size) * sigma;
        let x: Vec<f64> = (0..size).map(|i| ((i * 37 % 17) as f64 - 8.0) / 5.0).collect();
        let mut y = vec![0.0; size];
        op.apply_column(&mut y, &x);
        let back = &a * DVector::from_column_slice(&y) / scale;
        let error = (back - DVector::from_column_slice(&x)).amax();
        assert!(error < 1e-12, "{error}");
    }
}
