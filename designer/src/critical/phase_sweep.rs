//! Crossing frequencies for any structure, by sweeping the phase (reference
//! §2, method 5).
//!
//! Both the first-order `x' = A0 x + A1 x(t - tau)` and the second-order loop
//! of Eq. (28) have a characteristic matrix on the imaginary axis of the form
//!
//! `Delta(omega, phi) = P0 + i omega P1 - omega^2 P2 + e^{-i phi} Q`,
//!
//! with `phi = omega tau mod 2 pi` (first order: `P0 = -A0, P1 = I, P2 = 0,
//! Q = -A1`; second order: `P0 = K, P1 = C, P2 = M, Q = K_d`). A root
//! `s = i omega` at some delay means `i omega` is an eigenvalue of the
//! first-order matrix `A(phi) = A0 + e^{-i phi} A1`. The phase lives on a
//! compact circle, so:
//!
//! 1. the eigenvalues of `A(phi)` are computed on a grid of `phi` (offset by
//!    half a step, so that the structural crossings at `phi = 0` and
//!    `phi = pi` of undamped loops fall between grid points); for an undamped
//!    second-order loop they are `+-sqrt(mu)`, `mu` the eigenvalues of the
//!    n x n matrix `-M^-1 (K + e^{-i phi} K_d)`, which is 8 times cheaper;
//! 2. eigenvalues are matched between the ends of each step (closest pairs
//!    first), and every one within twice its own motion over the step of
//!    the imaginary axis seeds Newton's method on the two real equations
//!    `Re, Im det Delta(omega, phi) = 0` in `(phi, omega)`:
//!    `1 + L_omega d omega + L_phi d phi = 0` with the log-derivatives
//!    `L_x = tr(Delta^-1 dDelta/dx)`, converging to rounding level;
//! 3. a step that must hold more crossings than were found in it is
//!    bisected until it is explained: matched eigenvalues on opposite sides
//!    of the imaginary axis at its ends (for an undamped loop, matched `mu`
//!    on opposite sides of the negative real axis, as the eigenvalues come in
//!    pairs `+-lambda` and the number right of the axis never changes), and
//!    a change in the number of eigenvalues with `Re > 0` (needs no
//!    matching) each demand a crossing.
//!
//! All crossings are kept for this bookkeeping, also those with `omega < 0`
//! (the mirror images `(2 pi - phi, -omega)` of the positive ones, by
//! conjugate symmetry); only `omega > 0` is returned.

use std::f64::consts::PI;

use nalgebra::DMatrix;

use super::{CriticalError, Family};
use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::C64;

/// A crossing must reach this relative residual `sigma_min(Delta) / scale`.
const RESIDUAL_TOLERANCE: f64 = 1e-10;

/// Phases closer than this, rad, are one crossing.
const SAME_PHASE: f64 = 1e-8;

/// Deepest bisection of a grid step.
const MAX_DEPTH: usize = 40;

/// The crossing families `(phi, omega)`, `omega > 0`, of
/// `x' = A0 x + A1 x(t - tau)` (shapes checked by the caller).
pub fn families(a0: &DMatrix<f64>, a1: &DMatrix<f64>) -> Result<Vec<Family>, CriticalError> {
    let d = a0.nrows();
    let c = |m: &DMatrix<f64>| m.map(C64::from);
    let pencil = Pencil {
        p0: c(&-a0),
        p1: DMatrix::identity(d, d),
        p2: DMatrix::zeros(d, d),
        q: c(&-a1),
        eigen: Eigen::FirstOrder { a0: c(a0), a1: c(a1) },
        frequency: a0.norm() + a1.norm(),
    };
    Sweep::new(pencil).run()
}

/// The crossing families of `M q'' + C q' + K q + K_d q(t - tau) = 0`
/// (shapes and an invertible M checked by the caller).
pub fn families_second_order(system: &DelayedSecondOrder) -> Result<Vec<Family>, CriticalError> {
    let c = |m: &DMatrix<f64>| m.map(C64::from);
    let lu = system.mass.clone().lu();
    let solve = |m: &DMatrix<f64>| lu.solve(m).ok_or(CriticalError::SingularMass);
    let (mk, mkd) = (solve(&system.stiffness)?, solve(&system.delayed_stiffness)?);
    let mc = solve(&system.damping)?;
    let frequency = (mk.norm() + mkd.norm()).sqrt() + mc.norm();
    let eigen = if system.damping.iter().all(|v| *v == 0.0) {
        Eigen::Undamped { mk: c(&-mk), mkd: c(&-mkd) }
    } else {
        let mut balanced = system.clone();
        balanced.tau = 1.0;
        let dde = balanced.to_dde().map_err(|_| CriticalError::SingularMass)?;
        let d = dde.dim();
        let a1 = dde.delayed.first().map_or_else(|| DMatrix::zeros(d, d), |(_, a1)| a1.clone());
        Eigen::FirstOrder { a0: c(&dde.a0), a1: c(&a1) }
    };
    let pencil = Pencil {
        p0: c(&system.stiffness),
        p1: c(&system.damping),
        p2: c(&system.mass),
        q: c(&system.delayed_stiffness),
        eigen,
        frequency,
    };
    Sweep::new(pencil).run()
}

/// `Delta(omega, phi) = P0 + i omega P1 - omega^2 P2 + e^{-i phi} Q` and the
/// first-order eigenvalues that go with it.
struct Pencil {
    p0: DMatrix<C64>,
    p1: DMatrix<C64>,
    p2: DMatrix<C64>,
    q: DMatrix<C64>,
    eigen: Eigen,
    /// A typical size of the eigenvalues, rad/s (thresholds on Re and omega).
    frequency: f64,
}

/// How the eigenvalues of `A(phi)` are computed.
enum Eigen {
    /// `eig(A0 + z A1)`.
    FirstOrder { a0: DMatrix<C64>, a1: DMatrix<C64> },
    /// `+-sqrt(eig(mk + z mkd))` with `mk = -M^-1 K`, `mkd = -M^-1 K_d`.
    Undamped { mk: DMatrix<C64>, mkd: DMatrix<C64> },
}

impl Pencil {
    fn delta(&self, phi: f64, omega: f64) -> DMatrix<C64> {
        &self.p0 + &self.p1 * C64::new(0.0, omega) - &self.p2 * C64::from(omega * omega)
            + &self.q * C64::from_polar(1.0, -phi)
    }

    /// The size of the terms of `Delta` at `omega`.
    fn scale(&self, omega: f64) -> f64 {
        self.p0.norm() + omega.abs() * self.p1.norm() + omega * omega * self.p2.norm() + self.q.norm()
    }

    /// The tracked branch values at `phi`: the eigenvalues of `A(phi)`, or
    /// for an undamped loop the eigenvalues `mu` of `mk + e^{-i phi} mkd`
    /// (those of `A(phi)` are `+-sqrt(mu)`).
    fn branches(&self, phi: f64) -> Result<Vec<C64>, CriticalError> {
        let z = C64::from_polar(1.0, -phi);
        let a = match &self.eigen {
            Eigen::FirstOrder { a0, a1 } => a0 + a1 * z,
            Eigen::Undamped { mk, mkd } => mk + mkd * z,
        };
        let size = a.nrows();
        let values = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, 1000 * size.max(10))
            .and_then(|schur| schur.eigenvalues())
            .ok_or(CriticalError::EigenNoConvergence { phi })?;
        Ok(values.iter().copied().collect())
    }

    /// The eigenvalues of `A(phi)` from the branch values.
    fn eigenvalues(&self, branches: &[C64]) -> Vec<C64> {
        match self.eigen {
            Eigen::FirstOrder { .. } => branches.to_vec(),
            Eigen::Undamped { .. } => branches.iter().flat_map(|mu| [mu.sqrt(), -mu.sqrt()]).collect(),
        }
    }

    /// How many crossings `[a, b]` must hold, at least: branches matched
    /// between the ends (nearest first) that pass the imaginary axis (first
    /// order), or the negative real axis `mu = -omega^2` (undamped: two
    /// crossings, `+-i omega`, each); for first order also the change in the
    /// number of eigenvalues with `Re > 0`, which needs no matching. A wrong
    /// match only asks for more bisection, which makes the match right.
    fn required(&self, a: &Sample, b: &Sample) -> usize {
        let pairs = matching(&a.branches, &b.branches);
        match self.eigen {
            Eigen::FirstOrder { .. } => {
                let passes = pairs.iter().filter(|(p, q)| p.re * q.re < 0.0).count();
                passes.max(a.unstable.abs_diff(b.unstable))
            }
            Eigen::Undamped { .. } => {
                let passes = pairs
                    .iter()
                    .filter(|(p, q)| {
                        // Where the segment from p to q meets the real axis.
                        p.im * q.im < 0.0 && p.re - p.im * (q.re - p.re) / (q.im - p.im) < 0.0
                    })
                    .count();
                2 * passes
            }
        }
    }

    fn sigma_min(&self, phi: f64, omega: f64) -> f64 {
        self.delta(phi, omega).svd(false, false).singular_values.min()
    }
}

/// One crossing `(phi, omega)`, any sign of omega.
#[derive(Debug, Clone, Copy)]
struct Root {
    phi: f64,
    omega: f64,
    /// Number of tiny singular values of `Delta` (eigenvalues crossing together).
    multiplicity: usize,
}

/// The branch values at one phase and how many eigenvalues have `Re > 0`.
#[derive(Debug, Clone)]
struct Sample {
    phi: f64,
    /// The branch values ([`Pencil::branches`]).
    branches: Vec<C64>,
    /// How many eigenvalues of `A(phi)` have `Re > 0`.
    unstable: usize,
}

struct Sweep {
    pencil: Pencil,
    roots: Vec<Root>,
}

impl Sweep {
    fn new(pencil: Pencil) -> Self {
        Self { pencil, roots: Vec::new() }
    }

    fn run(mut self) -> Result<Vec<Family>, CriticalError> {
        let p = &self.pencil;
        let at_zero = &p.p0 + &p.q;
        let ratio = at_zero.svd(false, false).singular_values.min() / (p.p0.norm() + p.q.norm()).max(f64::MIN_POSITIVE);
        if ratio <= 1e-12 {
            return Err(CriticalError::RootAtZero { ratio });
        }
        if p.q.iter().all(|v| *v == C64::new(0.0, 0.0)) {
            // No delayed term: the roots do not move with tau.
            let fixed = p.eigenvalues(&p.branches(0.0)?).into_iter().find(|l| l.re.abs() <= 1e-12 * p.frequency);
            return match fixed {
                Some(l) => Err(CriticalError::FixedImaginaryRoot { omega: l.im.abs() }),
                None => Ok(vec![]),
            };
        }
        let d = p.p0.nrows() * if matches!(p.eigen, Eigen::Undamped { .. }) { 2 } else { 1 };
        let points = 2 * (64 + 2 * d);
        let step = 2.0 * PI / points as f64;
        let samples = (0..points).map(|k| self.sample((k as f64 + 0.5) * step)).collect::<Result<Vec<_>, _>>()?;
        let mut wrap = samples[0].clone();
        wrap.phi += 2.0 * PI;
        let intervals: Vec<(&Sample, &Sample)> =
            samples.windows(2).map(|w| (&w[0], &w[1])).chain([(&samples[points - 1], &wrap)]).collect();
        for (a, b) in &intervals {
            self.seed(a, b)?;
        }
        for (a, b) in &intervals {
            self.resolve((*a).clone(), (*b).clone())?;
        }
        let floor = 1e-10 * self.pencil.frequency;
        let mut families: Vec<Family> =
            self.roots.iter().filter(|r| r.omega > floor).map(|r| Family { phi: r.phi, omega: r.omega }).collect();
        families.sort_by(|a, b| a.omega.total_cmp(&b.omega).then(a.phi.total_cmp(&b.phi)));
        Ok(families)
    }

    fn sample(&self, phi: f64) -> Result<Sample, CriticalError> {
        let branches = self.pencil.branches(phi)?;
        let unstable = self.pencil.eigenvalues(&branches).iter().filter(|l| l.re > 0.0).count();
        Ok(Sample { phi, branches, unstable })
    }

    /// Newton from every eigenvalue near the axis at either end of `[a, b]`:
    /// within twice its own motion over the step (branches matched between
    /// the ends) plus a rounding margin.
    fn seed(&mut self, a: &Sample, b: &Sample) -> Result<(), CriticalError> {
        let margin = 1e-9 * self.pencil.frequency;
        let mut seeds: Vec<(f64, f64)> = Vec::new();
        for (p, q) in matching(&a.branches, &b.branches) {
            let (ends, motion) = match self.pencil.eigen {
                Eigen::FirstOrder { .. } => ([p, q], (p - q).norm()),
                // The pair +-sqrt(mu): the principal roots may swap sign.
                Eigen::Undamped { .. } => {
                    let (rp, rq) = (p.sqrt(), q.sqrt());
                    ([rp, rq], (rp - rq).norm().min((rp + rq).norm()))
                }
            };
            for (phi, l) in [(a.phi, ends[0]), (b.phi, ends[1])] {
                if l.re.abs() <= 2.0 * motion + margin {
                    seeds.push((phi, l.im));
                    if matches!(self.pencil.eigen, Eigen::Undamped { .. }) {
                        seeds.push((phi, -l.im));
                    }
                }
            }
        }
        for (phi0, omega0) in seeds {
            if let Some((phi, omega)) = self.newton(phi0, omega0) {
                self.add(phi, omega)?;
            }
        }
        Ok(())
    }

    /// Bisects `[a, b]` until it holds as many crossings as it must
    /// ([`Pencil::required`]), seeding Newton at each new sample.
    fn resolve(&mut self, a: Sample, b: Sample) -> Result<(), CriticalError> {
        let mut stack = vec![(a, b, 0usize)];
        while let Some((a, b, depth)) = stack.pop() {
            if self.found_in(a.phi, b.phi) >= self.pencil.required(&a, &b) {
                continue;
            }
            if depth >= MAX_DEPTH || b.phi - a.phi < 1e-12 {
                return Err(CriticalError::SweepIncomplete { from: a.phi, to: b.phi });
            }
            // An uneven split never lands on phi = pi exactly.
            let mid = self.sample(a.phi + 0.4619397662556434 * (b.phi - a.phi))?;
            self.seed(&a, &mid)?;
            self.seed(&mid, &b)?;
            stack.push((mid.clone(), b, depth + 1));
            stack.push((a, mid, depth + 1));
        }
        Ok(())
    }

    /// Crossings (with multiplicity) with phase in `[from, to]` (`to` may
    /// pass `2 pi`).
    fn found_in(&self, from: f64, to: f64) -> usize {
        let inside = |p: f64| p >= from - SAME_PHASE && p <= to + SAME_PHASE;
        self.roots.iter().filter(|r| inside(r.phi) || inside(r.phi + 2.0 * PI)).map(|r| r.multiplicity).sum()
    }

    /// Records a converged crossing once, or fails if it is a root for every phase.
    fn add(&mut self, phi: f64, omega: f64) -> Result<(), CriticalError> {
        let mut phi = phi.rem_euclid(2.0 * PI);
        if phi < 1e-10 || 2.0 * PI - phi < 1e-10 {
            phi = 0.0;
        }
        let circular = |p: f64, q: f64| {
            let d = (p - q).rem_euclid(2.0 * PI);
            d.min(2.0 * PI - d)
        };
        let close = SAME_PHASE * (omega.abs() + self.pencil.frequency);
        if self.roots.iter().any(|r| circular(r.phi, phi) <= SAME_PHASE && (r.omega - omega).abs() <= close) {
            return Ok(());
        }
        let scale = self.pencil.scale(omega);
        let sv = self.pencil.delta(phi, omega).svd(false, false).singular_values;
        if !(sv.min() <= RESIDUAL_TOLERANCE * scale) {
            return Ok(());
        }
        // A root for two unrelated phases as well is a root for every delay.
        let elsewhere = |shift: f64| self.pencil.sigma_min(phi + shift, omega) <= RESIDUAL_TOLERANCE * scale;
        if elsewhere(1.0) && elsewhere(2.3) {
            return Err(CriticalError::FixedImaginaryRoot { omega: omega.abs() });
        }
        let multiplicity = sv.iter().filter(|v| **v <= 1e-8 * scale).count().max(1);
        self.roots.push(Root { phi, omega, multiplicity });
        Ok(())
    }

    /// Newton's method on `det Delta(omega, phi) = 0` for the real pair
    /// `(phi, omega)`: with `L_omega = tr(Delta^-1 (i P1 - 2 omega P2))` and
    /// `L_phi = -i e^{-i phi} tr(Delta^-1 Q)`, solve the real 2 x 2 system
    /// `Re, Im (1 + L_omega d omega + L_phi d phi) = 0`. `None` when the
    /// Jacobian is singular (a tangency, or no crossing nearby).
    fn newton(&self, phi0: f64, omega0: f64) -> Option<(f64, f64)> {
        let p = &self.pencil;
        let (mut phi, mut omega) = (phi0, omega0);
        let trace_of_product = |a: &DMatrix<C64>, b: &DMatrix<C64>| -> C64 {
            (0..a.nrows()).flat_map(|j| (0..a.ncols()).map(move |k| (j, k))).map(|(j, k)| a[(j, k)] * b[(k, j)]).sum()
        };
        for _ in 0..100 {
            let Some(inverse) = p.delta(phi, omega).lu().try_inverse() else { return Some((phi, omega)) };
            let d_omega_matrix = &p.p1 * C64::new(0.0, 1.0) - &p.p2 * C64::from(2.0 * omega);
            let l_omega = trace_of_product(&inverse, &d_omega_matrix);
            let l_phi = C64::new(0.0, -1.0) * C64::from_polar(1.0, -phi) * trace_of_product(&inverse, &p.q);
            let det = l_omega.re * l_phi.im - l_phi.re * l_omega.im;
            if !(det.abs() > 0.0) || !det.is_finite() {
                return None;
            }
            let (mut d_omega, mut d_phi) = (-l_phi.im / det, l_omega.im / det);
            // Damp steps that leave the neighbourhood of the seed.
            let reach = 0.3 * (omega.abs() + p.frequency);
            let limit = (0.3 / d_phi.abs()).min(reach / d_omega.abs()).min(1.0);
            d_omega *= limit;
            d_phi *= limit;
            omega += d_omega;
            phi += d_phi;
            if d_omega.abs() <= 1e-14 * (omega.abs() + p.frequency) && d_phi.abs() <= 1e-14 {
                return Some((phi, omega));
            }
        }
        Some((phi, omega))
    }
}

/// Pairs each point of `p` with a distinct point of `q`, closest pairs first.
fn matching(p: &[C64], q: &[C64]) -> Vec<(C64, C64)> {
    let mut candidates: Vec<(f64, usize, usize)> = p
        .iter()
        .enumerate()
        .flat_map(|(i, a)| q.iter().enumerate().map(move |(j, b)| ((a - b).norm(), i, j)))
        .collect();
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut used_p, mut used_q) = (vec![false; p.len()], vec![false; q.len()]);
    let mut pairs = Vec::with_capacity(p.len().min(q.len()));
    for (_, i, j) in candidates {
        if !used_p[i] && !used_q[j] {
            used_p[i] = true;
            used_q[j] = true;
            pairs.push((p[i], q[j]));
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matching_pairs_nearest_first() {
        let c = |re: f64, im: f64| C64::new(re, im);
        let pairs = matching(&[c(0.0, 1.0), c(0.0, 1.1)], &[c(0.0, 1.12), c(0.01, 0.99)]);
        assert_eq!(pairs, vec![(c(0.0, 1.0), c(0.01, 0.99)), (c(0.0, 1.1), c(0.0, 1.12))]);
    }

    #[test]
    fn scalar_first_order_crossing_is_exact() {
        // x' = -x(t - tau): s = i at tau = pi / 2 (phi = pi / 2).
        let families = families(&DMatrix::zeros(1, 1), &DMatrix::from_element(1, 1, -1.0)).expect("sweep");
        assert_eq!(families.len(), 1);
        assert!((families[0].omega - 1.0).abs() < 1e-14 && (families[0].phi - PI / 2.0).abs() < 1e-14);
    }
}
