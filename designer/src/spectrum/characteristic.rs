//! The characteristic matrix in its smallest form,
//! `Delta(s) = s^2 M2 + s M1 + M0 + sum_k e^{-s tau_k} B_k` (n x n), with
//! the norms that bound its roots and scale its backward errors computed
//! once.
//!
//! For `M q'' + C q' + K q + K_d q(t - tau) = 0` this is the second-order
//! matrix of Eq. (30), `M s^2 + C s + K + K_d e^{-s tau}`, half the size of
//! the first-order form's `s I - A0 - sum_k A_k e^{-s tau_k}` (which is the
//! case `M2 = 0`, `M1 = I`, `M0 = -A0`, `B_k = -A_k`). Both have the same
//! roots with the same multiplicities.

use nalgebra::{DMatrix, DVector};

use super::SpectrumError;
use super::dde::{C64, Dde};

/// `Delta(s) = s^2 M2 + s M1 + M0 + sum_k e^{-s tau_k} B_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct CharacteristicMatrix {
    m2: Option<DMatrix<f64>>,
    m1: DMatrix<f64>,
    m0: DMatrix<f64>,
    delayed: Vec<(f64, DMatrix<f64>)>,
    /// Spectral norms of M2, M1, M0, B_k (for backward errors).
    norms: Norms,
    /// Spectral norms of the coefficients after the leading one is divided
    /// out (for the disc that holds the roots).
    monic: Norms,
    /// For a first-order matrix, the norms of the squared terms:
    /// `|A0^2|`, and `|A0 A_k + A_k A0|`, `|A_j A_k + A_k A_j|` (j <= k,
    /// halved on the diagonal), with their delays.
    squared: Option<Squared>,
    /// The bordering vector of Newton's method (fixed, pseudo-random).
    border: DVector<C64>,
}

#[derive(Debug, Clone, PartialEq)]
struct Squared {
    a0: f64,
    mixed: Vec<(f64, f64)>,
    pairs: Vec<(f64, f64, f64)>,
}

#[derive(Debug, Clone, PartialEq)]
struct Norms {
    m2: f64,
    m1: f64,
    m0: f64,
    delayed: Vec<f64>,
}

/// Where Newton's method on the bordered system ended.
#[derive(Debug, Clone)]
pub struct NewtonRoot {
    /// The last iterate.
    pub s: C64,
    /// The right null vector at `s` (unit length).
    pub v: DVector<C64>,
    /// The step fell below `1e-13 (1 + |s|)`.
    pub converged: bool,
    /// The steps shrank only linearly (a multiple root, or a cluster).
    pub linear: bool,
}

fn spectral_norm(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() { 0.0 } else { m.clone().svd(false, false).singular_values.max() }
}

impl CharacteristicMatrix {
    /// `s I - A0 - sum_k A_k e^{-s tau_k}` of a first-order DDE.
    pub fn first_order(dde: &Dde) -> Self {
        let d = dde.dim();
        let delayed = dde.delayed.iter().map(|(t, a)| (*t, -a)).collect();
        Self::new(None, DMatrix::identity(d, d), -&dde.a0, delayed).expect("the identity is invertible")
    }

    /// `s^2 M + s C + K + sum_k e^{-s tau_k} K_k` of a second-order system;
    /// `Err` when `M` is singular.
    pub fn second_order(
        mass: &DMatrix<f64>,
        damping: &DMatrix<f64>,
        stiffness: &DMatrix<f64>,
        delayed: Vec<(f64, DMatrix<f64>)>,
    ) -> Result<Self, SpectrumError> {
        Self::new(Some(mass.clone()), damping.clone(), stiffness.clone(), delayed)
    }

    fn new(
        m2: Option<DMatrix<f64>>,
        m1: DMatrix<f64>,
        m0: DMatrix<f64>,
        delayed: Vec<(f64, DMatrix<f64>)>,
    ) -> Result<Self, SpectrumError> {
        let n = m0.nrows();
        let lead = m2.as_ref().unwrap_or(&m1).clone().lu();
        let scaled = |m: &DMatrix<f64>| lead.solve(m).ok_or(SpectrumError::SingularLeading);
        let norms = Norms {
            m2: m2.as_ref().map_or(0.0, spectral_norm),
            m1: spectral_norm(&m1),
            m0: spectral_norm(&m0),
            delayed: delayed.iter().map(|(_, b)| spectral_norm(b)).collect(),
        };
        let monic = Norms {
            m2: 1.0,
            m1: if m2.is_some() { spectral_norm(&scaled(&m1)?) } else { 1.0 },
            m0: spectral_norm(&scaled(&m0)?),
            delayed: delayed.iter().map(|(_, b)| scaled(b).map(|x| spectral_norm(&x))).collect::<Result<_, _>>()?,
        };
        let squared = m2.is_none().then(|| {
            let b: Vec<(f64, &DMatrix<f64>)> = delayed.iter().map(|(t, b)| (*t, b)).collect();
            let sym = |x: &DMatrix<f64>, y: &DMatrix<f64>| spectral_norm(&(x * y + y * x));
            Squared {
                a0: spectral_norm(&(&m0 * &m0)),
                mixed: b.iter().map(|(t, bk)| (*t, sym(&m0, bk))).collect(),
                pairs: (0..b.len())
                    .flat_map(|j| (j..b.len()).map(move |k| (j, k)))
                    .map(|(j, k)| {
                        let norm = sym(b[j].1, b[k].1) * if j == k { 0.5 } else { 1.0 };
                        (b[j].0, b[k].0, norm)
                    })
                    .collect(),
            }
        });
        // Deterministic, unlikely to be orthogonal to any left null vector,
        // and real (so that iterates from a real point stay real).
        let border = DVector::from_fn(n, |i, _| C64::new(1.0 + 0.618 * ((i * 7 % 11) as f64), 0.0));
        let border = border.unscale(border.norm());
        Ok(Self { m2, m1, m0, delayed, norms, monic, squared, border })
    }

    /// The size n.
    pub fn dim(&self) -> usize {
        self.m0.nrows()
    }

    /// The delays.
    pub fn delays(&self) -> impl Iterator<Item = f64> + '_ {
        self.delayed.iter().map(|(t, _)| *t)
    }

    /// The same coefficients with other delays (as many as before), or
    /// `None`: `Delta(s)` of the same system at another delay, without
    /// computing the norms again.
    pub fn with_delays(&self, delays: &[f64]) -> Option<Self> {
        (delays.len() == self.delayed.len()).then(|| {
            let mut out = self.clone();
            for ((tau, _), t) in out.delayed.iter_mut().zip(delays) {
                *tau = *t;
            }
            out
        })
    }

    /// `det Delta(s) / |det Delta(s)|`, or `None` where `Delta(s)` is
    /// singular to working precision (the phase never overflows, where the
    /// determinant of a large matrix can).
    pub fn determinant_phase(&self, s: C64) -> Option<C64> {
        Lu::new(self.matrix(s)).determinant_phase()
    }

    /// One step of inverse iteration at `s`, `Delta(s)^-1 b` normalized: the
    /// null vector of the root nearest `s`, as far as that root is nearer
    /// than the others. Without it the bordering vector is arbitrary, and
    /// `det B(s)` has zeros (poles of the bordered function) between the
    /// roots that can throw Newton's first steps to a neighbouring root.
    fn inverse_iteration(&self, s: C64) -> DVector<C64> {
        let b = DMatrix::from_column_slice(self.dim(), 1, self.border.as_slice());
        match Lu::new(self.matrix(s)).solve(&b) {
            Some(x) if x.norm() > 0.0 => x.column(0).unscale(x.norm()),
            _ => self.border.clone(),
        }
    }

    /// `Delta(s)` alone.
    fn matrix(&self, s: C64) -> DMatrix<C64> {
        let e: Vec<C64> = self.delayed.iter().map(|(tau, _)| (-s * *tau).exp()).collect();
        let s2 = s * s;
        DMatrix::from_fn(self.dim(), self.dim(), |i, j| {
            let mut v = C64::from(self.m0[(i, j)]) + s * self.m1[(i, j)];
            if let Some(m2) = &self.m2 {
                v += s2 * m2[(i, j)];
            }
            for ((_, b), e) in self.delayed.iter().zip(&e) {
                v += e * b[(i, j)];
            }
            v
        })
    }

    /// `Delta(s)` and `Delta'(s) = 2 s M2 + M1 - sum_k tau_k e^{-s tau_k} B_k`.
    pub fn at(&self, s: C64) -> (DMatrix<C64>, DMatrix<C64>) {
        let e: Vec<C64> = self.delayed.iter().map(|(tau, _)| -(-s * *tau).exp() * *tau).collect();
        let slope = DMatrix::from_fn(self.dim(), self.dim(), |i, j| {
            let mut v = C64::from(self.m1[(i, j)]);
            if let Some(m2) = &self.m2 {
                v += 2.0 * s * m2[(i, j)];
            }
            for ((_, b), e) in self.delayed.iter().zip(&e) {
                v += e * b[(i, j)];
            }
            v
        });
        (self.matrix(s), slope)
    }

    /// A radius that holds every root with real part `>= r`: with
    /// `Delta(s) v = 0`, `|v| = 1`, dividing by the leading coefficient gives
    /// `|s|^2 <= |s| |M2^-1 M1| + |M2^-1 M0| + sum_k |M2^-1 B_k| e^{-r tau_k}`
    /// (spectral norms), whose positive root is the radius. For a
    /// first-order matrix, `s v = (A0 + sum_k e^{-s tau_k} A_k) v` gives
    /// `|s| <= |A0| + sum_k |A_k| e^{-r tau_k}`, and applied twice
    /// `|s|^2 <= |A0^2| + sum_k |A0 A_k + A_k A0| e^{-r tau_k} + sum_{j <= k}
    /// |A_j A_k + A_k A_j| e^{-r (tau_j + tau_k)}` (halved for j = k), far
    /// smaller when the delayed terms are nilpotent (as in the first-order
    /// form of a second-order system): the smaller of the two.
    pub fn root_radius(&self, r: f64) -> f64 {
        let grow = |norm: f64, tau: f64| if norm == 0.0 { 0.0 } else { norm * (-r * tau).exp() };
        let constant = self
            .delayed
            .iter()
            .zip(&self.monic.delayed)
            .fold(self.monic.m0, |acc, ((tau, _), norm)| acc + grow(*norm, *tau));
        match &self.squared {
            None => {
                let c = self.monic.m1;
                0.5 * (c + (c * c + 4.0 * constant).sqrt())
            }
            Some(sq) => {
                let mixed: f64 = sq.mixed.iter().map(|(t, n)| grow(*n, *t)).sum();
                let pairs: f64 = sq.pairs.iter().map(|(a, b, n)| grow(*n, a + b)).sum();
                constant.min((sq.a0 + mixed + pairs).sqrt())
            }
        }
    }

    /// The size of the terms of `Delta(s)`: `|s|^2 |M2| + |s| |M1| + |M0| +
    /// sum_k |e^{-s tau_k}| |B_k|`, the scale of its backward errors.
    pub fn scale(&self, s: C64) -> f64 {
        let r = s.norm();
        let terms = r * r * self.norms.m2 + r * self.norms.m1 + self.norms.m0;
        self.delayed.iter().zip(&self.norms.delayed).fold(terms, |acc, ((tau, _), n)| acc + n * (-s.re * tau).exp())
    }

    /// The normwise backward error of the pair `(s, v)`:
    /// `|Delta(s) v| / (|v| scale(s))` (Tisseur, for matrix polynomials):
    /// the smallest relative change of the coefficients that makes `s` an
    /// exact root with eigenvector `v`.
    pub fn backward_error(&self, s: C64, v: &DVector<C64>) -> f64 {
        let (delta, _) = self.at(s);
        (delta * v).norm() / (v.norm() * self.scale(s)).max(f64::MIN_POSITIVE)
    }

    /// The backward error of `s` with the best vector:
    /// `sigma_min(Delta(s)) / scale(s)` (one SVD; for the borderline cases).
    pub fn residual(&self, s: C64) -> f64 {
        let (delta, _) = self.at(s);
        delta.svd(false, false).singular_values.min() / self.scale(s).max(f64::MIN_POSITIVE)
    }

    /// `d/ds log det Delta(s) = tr(Delta(s)^-1 Delta'(s))`, or `None` where
    /// `Delta(s)` is numerically singular.
    pub fn log_derivative(&self, s: C64) -> Option<C64> {
        let (delta, slope) = self.at(s);
        let t = Lu::new(delta).solve(&slope)?.trace();
        (t.re.is_finite() && t.im.is_finite()).then_some(t)
    }

    /// Newton's method on the bordered system (Ruhe; Andrew, Chu and
    /// Lancaster): with `B(s) = [[Delta(s), b], [c^H, 0]]`, the solution
    /// of `B [x; f] = [0; 1]` has `f(s) = det Delta(s) / det B(s)`, zero
    /// exactly at the roots, and `B [y; f'] = [-Delta'(s) x; 0]` gives its
    /// derivative from the same factorization; `s <- s - f / f'`, and
    /// `c <- x / |x|` (the right null vector as it converges). One LU of
    /// size n + 1 and two solves per step, against the n right-hand sides
    /// of `tr(Delta^-1 Delta')`. `c0` is a first guess of the null vector
    /// (without one, a step of inverse iteration at `s0` makes it).
    ///
    /// Steps are capped at `0.5 (1 + |s|)` (an iterate far outside the basin
    /// cannot jump to an unrelated root). Converges quadratically to simple
    /// roots and linearly to multiple ones, down to about `eps^(1/m)`.
    pub fn newton(&self, s0: C64, c0: Option<&DVector<C64>>) -> NewtonRoot {
        let n = self.dim();
        let mut s = s0;
        let mut c = match c0.filter(|c| c.len() == n && c.norm() > 0.0) {
            Some(c) => c.unscale(c.norm()),
            None => self.inverse_iteration(s0),
        };
        let mut steps: Vec<f64> = Vec::new();
        for _ in 0..60 {
            let (delta, slope) = self.at(s);
            let mut bordered = DMatrix::<C64>::zeros(n + 1, n + 1);
            bordered.view_mut((0, 0), (n, n)).copy_from(&delta);
            bordered.view_mut((0, n), (n, 1)).copy_from(&self.border);
            bordered.view_mut((n, 0), (1, n)).copy_from(&c.adjoint());
            let lu = Lu::new(bordered);
            let mut e = DMatrix::<C64>::zeros(n + 1, 1);
            e[n] = C64::new(1.0, 0.0);
            let Some(xf) = lu.solve(&e) else { break };
            let x = xf.rows(0, n).column(0).clone_owned();
            let mut rhs = DMatrix::<C64>::zeros(n + 1, 1);
            rhs.rows_mut(0, n).copy_from(&(-(&slope * &x)));
            let Some(yg) = lu.solve(&rhs) else { break };
            let (f, df) = (xf[n], yg[n]);
            let norm = x.norm();
            if norm > 0.0 && norm.is_finite() {
                c = x.unscale(norm);
            }
            let mut step = f / df;
            if !(step.re.is_finite() && step.im.is_finite()) {
                // f = 0 to rounding: s is a root (or the bordering failed).
                return NewtonRoot { s, v: c, converged: f.norm() == 0.0, linear: false };
            }
            let limit = 0.5 * (1.0 + s.norm());
            if step.norm() > limit {
                step *= limit / step.norm();
            }
            s -= step;
            steps.push(step.norm());
            if step.norm() <= 1e-13 * (1.0 + s.norm()) {
                let linear = linear_rate(&steps);
                return NewtonRoot { s, v: c, converged: true, linear };
            }
        }
        let linear = linear_rate(&steps);
        NewtonRoot { s, v: c, converged: false, linear }
    }
}

/// An LU factorization: nalgebra's below [`FAER_FROM`] (where faer's set-up
/// costs more than it saves), faer's blocked one above.
enum Lu {
    Small(nalgebra::LU<C64, nalgebra::Dyn, nalgebra::Dyn>),
    Large(faer::linalg::solvers::PartialPivLu<C64>),
}

/// Matrices from this size on are factored by faer.
const FAER_FROM: usize = 24;

impl Lu {
    fn new(a: DMatrix<C64>) -> Self {
        if a.nrows() < FAER_FROM {
            Self::Small(a.lu())
        } else {
            Self::Large(faer::Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)]).partial_piv_lu())
        }
    }

    /// `det A / |det A|` from the pivots and the permutation's sign.
    fn determinant_phase(&self) -> Option<C64> {
        let unit = |v: C64| (v.norm() > 0.0 && v.re.is_finite() && v.im.is_finite()).then(|| v.unscale(v.norm()));
        match self {
            Self::Small(lu) => {
                let u = lu.u();
                let sign: f64 = lu.p().determinant();
                (0..u.nrows()).try_fold(C64::new(sign, 0.0), |acc, i| Some(acc * unit(u[(i, i)])?))
            }
            Self::Large(lu) => {
                let (u, (forward, _)) = (lu.U(), lu.P().arrays());
                // The sign of the permutation from its cycles.
                let mut seen = vec![false; forward.len()];
                let mut sign = 1.0;
                for start in 0..forward.len() {
                    let (mut i, mut length) = (start, 0);
                    while !seen[i] {
                        seen[i] = true;
                        i = forward[i];
                        length += 1;
                    }
                    if length > 0 && length % 2 == 0 {
                        sign = -sign;
                    }
                }
                (0..u.nrows()).try_fold(C64::new(sign, 0.0), |acc, i| Some(acc * unit(u[(i, i)])?))
            }
        }
    }

    /// `A^-1 rhs`, or `None` where A is singular to working precision.
    fn solve(&self, rhs: &DMatrix<C64>) -> Option<DMatrix<C64>> {
        match self {
            Self::Small(lu) => lu.solve(rhs),
            Self::Large(lu) => {
                use faer::linalg::solvers::Solve;
                let x = lu.solve(faer::Mat::from_fn(rhs.nrows(), rhs.ncols(), |i, j| rhs[(i, j)]));
                let out = DMatrix::from_fn(rhs.nrows(), rhs.ncols(), |i, j| x[(i, j)]);
                out.iter().all(|v| v.re.is_finite() && v.im.is_finite()).then_some(out)
            }
        }
    }
}

/// Whether the steps shrank linearly, by a roughly constant factor
/// (`(m - 1) / m` for a root of multiplicity m), at least five times,
/// rather than quadratically. Capped steps far from a root (ratio 1) and the noise of
/// the last steps near a multiple root do not hide it.
fn linear_rate(steps: &[f64]) -> bool {
    steps.windows(2).filter(|w| (0.3..=0.9).contains(&(w[1] / w[0]))).count() >= 5
}
