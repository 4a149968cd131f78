//! Beyond the paper: choose `Kdp` inside the feasible cone of Eq. (36) and
//! the delay together, to minimize the spectral abscissa of the delayed
//! closed loop. The paper picks both by hand (§4.2, Fig. 6).
//!
//! Nelder-Mead on `(vec(Kdp), ln tau)`, started from a given design and from
//! scaled copies of it; a point outside the cone, or one whose spectrum
//! cannot be computed (after the engine's own retries; such points are
//! counted), is worse than any other. The abscissa is not smooth
//! (it is a maximum over roots, with cusps where roots collide), which is
//! why a derivative-free method is used.

use models::LinearPlant;
use nalgebra::DMatrix;

use crate::spectrum::{SpectrumOptions, rightmost};
use crate::under::design::closed_loop;
use crate::under::sensitivity::{Sensitivity, first_violation};

/// Most unknowns (`m n` entries of Kdp and the delay) the search takes: its
/// first simplex alone costs that many spectra plus one, and 120 steps per
/// start cannot move a simplex of many more. A 50-mass chain with one input
/// (51 unknowns) takes about 700 spectra.
pub const MAX_UNKNOWNS: usize = 64;

/// The optimized design.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimized {
    /// Kdp (m x n).
    pub kdp: DMatrix<f64>,
    /// tau, s.
    pub tau: f64,
    /// The spectral abscissa reached.
    pub abscissa: f64,
    /// Spectra computed.
    pub evaluations: usize,
    /// Spectra the engine could not compute even with its retries (each
    /// scored worse than any other point).
    pub failures: usize,
}

/// Minimizes the abscissa over `Kdp` (in the cone of `sensitivity`) and
/// `tau` in `(0, tau_max]`, from `(kdp0, tau0)`. With `tick_rate_hz`, the
/// delay is then rounded to a whole number of ticks and `Kdp` optimized
/// again at that delay (the optimum is a sharp cusp in tau, so rounding alone
/// would lose most of the gain).
#[allow(clippy::too_many_arguments)]
pub fn optimize(
    plant: &LinearPlant,
    kp: &DMatrix<f64>,
    sensitivity: &[Sensitivity],
    kdp0: &DMatrix<f64>,
    tau0: f64,
    tau_max: f64,
    tick_rate_hz: Option<f64>,
    options: &SpectrumOptions,
) -> Optimized {
    let (m, n) = kdp0.shape();
    let (mut evaluations, mut failures) = (0, 0);
    let mut objective = |x: &[f64]| -> f64 {
        let kdp = DMatrix::from_row_slice(m, n, &x[..m * n]);
        let tau = x[m * n].exp();
        if tau > tau_max || first_violation(sensitivity, &kdp).is_some() {
            return f64::INFINITY;
        }
        evaluations += 1;
        match rightmost(&closed_loop(plant, kp, &kdp, tau), 0.0, options) {
            Ok(s) => s.abscissa(),
            Err(_) => {
                failures += 1;
                f64::INFINITY
            }
        }
    };
    let start: Vec<f64> =
        kdp0.row_iter().flat_map(|r| r.iter().copied().collect::<Vec<_>>()).chain([tau0.ln()]).collect();
    let mut best = (start.clone(), objective(&start));
    for scale in [1.0, 0.5, 2.0] {
        let x0: Vec<f64> = start.iter().enumerate().map(|(i, v)| if i < m * n { v * scale } else { *v }).collect();
        let candidate = nelder_mead(&mut objective, &x0, 120);
        if candidate.1 < best.1 {
            best = candidate;
        }
    }
    let (mut x, mut abscissa) = best;
    if let Some(rate) = tick_rate_hz {
        let tau = ((x[m * n].exp() * rate).round().max(1.0) / rate).min(tau_max);
        let mut at_tau = |k: &[f64]| -> f64 {
            let mut full = k.to_vec();
            full.push(tau.ln());
            objective(&full)
        };
        let (k, a) = nelder_mead(&mut at_tau, &x[..m * n], 120);
        x = k.into_iter().chain([tau.ln()]).collect();
        abscissa = a;
    }
    let kdp = DMatrix::from_row_slice(m, n, &x[..m * n]);
    Optimized { kdp, tau: x[m * n].exp(), abscissa, evaluations, failures }
}

/// Nelder-Mead with the standard coefficients, `iterations` steps.
pub(crate) fn nelder_mead(f: &mut dyn FnMut(&[f64]) -> f64, x0: &[f64], iterations: usize) -> (Vec<f64>, f64) {
    let d = x0.len();
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(d + 1);
    simplex.push((x0.to_vec(), f(x0)));
    for i in 0..d {
        let mut x = x0.to_vec();
        x[i] += if x[i].abs() > 1e-3 { 0.15 * x[i].abs() } else { 0.1 };
        let v = f(&x);
        simplex.push((x, v));
    }
    let along = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> { a.iter().zip(b).map(|(p, q)| p + t * (q - p)).collect() };
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let centroid: Vec<f64> = (0..d).map(|j| simplex[..d].iter().map(|p| p.0[j]).sum::<f64>() / d as f64).collect();
        let worst = simplex[d].clone();
        let reflected = along(&centroid, &worst.0, -1.0);
        let fr = f(&reflected);
        if fr < simplex[0].1 {
            let expanded = along(&centroid, &worst.0, -2.0);
            let fe = f(&expanded);
            simplex[d] = if fe < fr { (expanded, fe) } else { (reflected, fr) };
        } else if fr < simplex[d - 1].1 {
            simplex[d] = (reflected, fr);
        } else {
            let contracted = along(&centroid, &worst.0, 0.5);
            let fc = f(&contracted);
            if fc < worst.1 {
                simplex[d] = (contracted, fc);
            } else {
                let best = simplex[0].0.clone();
                for p in simplex.iter_mut().skip(1) {
                    p.0 = along(&best, &p.0, 0.5);
                    p.1 = f(&p.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    simplex.swap_remove(0)
}
