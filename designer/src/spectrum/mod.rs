//! The spectrum engine: characteristic roots of linear retarded DDEs.
//!
//! Roots to the right of a vertical line are found in three stages:
//! 1. Chebyshev collocation of the infinitesimal generator ([`collocation`])
//!    gives approximations; its size is chosen so that its accurate part
//!    covers the disc that must hold every root right of the line
//!    ([`Dde::root_radius`]), and is enlarged until two sizes agree.
//! 2. Each approximation is refined by Newton's method on the exact
//!    characteristic matrix, and kept only if the relative residual
//!    `sigma_min(Delta(s))` is tiny: spurious eigenvalues of the
//!    discretization (reference oracle O8) never reach the output.
//! 3. The refined roots are grouped, and contour integrals on a small circle
//!    around each group (`contour.rs`) give the number m of roots inside (the
//!    argument principle) and their power sums `sum_i (s_i - c)^k`, k <= m;
//!    a circle whose count is not an integer to rounding (one passing near a
//!    root, or inside the rounding noise of a nearly multiple root) is
//!    widened. Newton's identities turn the sums into the m roots. Distinct
//!    ones are refined by Newton on the exact matrix and listed as simple
//!    roots, however close (two real roots where a complex pair meets the
//!    real axis, paper Fig. 6); ones that agree to the resolution of the sums
//!    (`10 eps^(1/m)` relative, or the sums' measured rounding noise) are one
//!    root of multiplicity m at their mean, exact where Newton alone stalls
//!    at `eps^(1/m)` (reference oracle O5a).

pub mod collocation;
mod contour;
mod dde;
mod refine;

pub use dde::{C64, Dde};

/// A characteristic root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// The root s.
    pub s: C64,
    /// Its algebraic multiplicity.
    pub multiplicity: usize,
    /// Relative residual `sigma_min(Delta(s))` over the size of its terms, at the reported s.
    pub residual: f64,
}

/// The characteristic roots with real part `>= right_of`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// The roots, rightmost first (then by descending imaginary part).
    pub roots: Vec<Root>,
    /// The line: every root with real part `>= right_of` is listed.
    pub right_of: f64,
    /// Collocation intervals N of the final discretization (0 for an ODE).
    pub nodes: usize,
    /// Size of the final collocation matrix.
    pub matrix_size: usize,
    /// False when the size limit stopped the enlargement before two sizes
    /// agreed: the list may then be incomplete.
    pub resolved: bool,
}

impl Spectrum {
    /// The largest real part of any listed root (`-inf` when none).
    pub fn abscissa(&self) -> f64 {
        self.roots.first().map_or(f64::NEG_INFINITY, |r| r.s.re)
    }

    /// Number of roots with real part `> threshold`, with multiplicity.
    pub fn count_right_of(&self, threshold: f64) -> usize {
        self.roots.iter().filter(|r| r.s.re > threshold).map(|r| r.multiplicity).sum()
    }

    /// Number of roots in the closed right half plane, with multiplicity: a
    /// root on the imaginary axis (to a relative `1e-10`) counts, since it
    /// rules out asymptotic stability.
    pub fn unstable_count(&self) -> usize {
        self.roots.iter().filter(|r| r.s.re >= -ON_LINE * (1.0 + r.s.norm())).map(|r| r.multiplicity).sum()
    }
}

/// Limits of the engine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumOptions {
    /// Largest collocation matrix to build.
    pub max_matrix_size: usize,
    /// Fewest collocation intervals.
    pub min_nodes: usize,
}

impl Default for SpectrumOptions {
    fn default() -> Self {
        Self { max_matrix_size: 2000, min_nodes: 12 }
    }
}

/// Why no spectrum could be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    /// A matrix entry or delay is not finite, or a delay is negative.
    #[error("the delay equation has a non-finite entry or a negative delay")]
    BadInput,
    /// The eigenvalue iteration of the collocation matrix did not converge.
    #[error("the eigenvalue iteration did not converge (collocation size {0})")]
    NoConvergence(usize),
}

/// Every characteristic root of `dde` with real part `>= right_of`.
pub fn roots_right_of(dde: &Dde, right_of: f64, options: &SpectrumOptions) -> Result<Spectrum, SpectrumError> {
    check(dde)?;
    let d = dde.dim();
    let tau = dde.tau_max();
    if tau == 0.0 {
        let roots = roots_at(dde, 0, right_of)?;
        return Ok(Spectrum { roots, right_of, nodes: 0, matrix_size: d, resolved: true });
    }
    let cap = (options.max_matrix_size / d).saturating_sub(1).max(options.min_nodes);
    let radius = dde.root_radius(right_of);
    let cover = (1.2 * radius * tau).ceil();
    let mut n = if cover.is_finite() { (cover as usize).saturating_add(options.min_nodes) } else { cap };
    n = n.min(cap);
    let mut previous = roots_at(dde, n, right_of)?;
    loop {
        let next_n = (n + n / 2).min(cap);
        if next_n == n {
            return Ok(spectrum(previous, right_of, n, d, false));
        }
        let next = roots_at(dde, next_n, right_of)?;
        if same_roots(&previous, &next) {
            return Ok(spectrum(next, right_of, next_n, d, true));
        }
        (previous, n) = (next, next_n);
    }
}

/// The rightmost characteristic roots: every root with real part at least
/// `abscissa - window`.
pub fn rightmost(dde: &Dde, window: f64, options: &SpectrumOptions) -> Result<Spectrum, SpectrumError> {
    check(dde)?;
    let d = dde.dim();
    let n = if dde.tau_max() == 0.0 {
        0
    } else {
        let cover = (1.2 * dde.root_radius(0.0) * dde.tau_max()).ceil() as usize;
        (cover + options.min_nodes).min((options.max_matrix_size / d).saturating_sub(1))
    };
    let mut approx = collocation::approximate_roots(dde, n).ok_or(SpectrumError::NoConvergence(n))?;
    approx.sort_by(|a, b| b.re.total_cmp(&a.re));
    let estimate = approx
        .iter()
        .take(64)
        .map(|&mu| refine::newton(dde, mu).0)
        .filter(|s| refine::residual(dde, *s) < 1e-6)
        .map(|s| s.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let estimate = if estimate.is_finite() { estimate } else { approx.first().map_or(0.0, |s| s.re) };
    // The estimate may be a stalled Newton iterate near a multiple root, off
    // by far more than a simple root would be: search a wider strip, then trim.
    let line = estimate - window - 0.05 * (1.0 + estimate.abs());
    let mut spectrum = roots_right_of(dde, line, options)?;
    let abscissa = spectrum.abscissa();
    if abscissa.is_finite() {
        spectrum.right_of = abscissa - window;
        spectrum.roots.retain(|r| r.s.re >= abscissa - window);
    }
    Ok(spectrum)
}

fn check(dde: &Dde) -> Result<(), SpectrumError> {
    let finite = |m: &nalgebra::DMatrix<f64>| m.iter().all(|v| v.is_finite());
    let ok = finite(&dde.a0)
        && dde.delayed.iter().all(|(t, a)| t.is_finite() && *t >= 0.0 && finite(a) && a.shape() == dde.a0.shape());
    ok.then_some(()).ok_or(SpectrumError::BadInput)
}

fn spectrum(roots: Vec<Root>, right_of: f64, n: usize, d: usize, resolved: bool) -> Spectrum {
    Spectrum { roots, right_of, nodes: n, matrix_size: d * (n + 1), resolved }
}

/// The same roots with the same total multiplicity, in any order (conjugate
/// pairs share a real part up to rounding, so sorted order is not stable).
/// Near a multiple or nearly multiple root one size may resolve two roots
/// where the other reports their cluster, and roots a rounding-noise apart
/// move by that noise: such roots (multiple, or with a neighbour within
/// `GROUP`) agree to `2 GROUP`.
fn same_roots(a: &[Root], b: &[Root]) -> bool {
    let total = |r: &[Root]| r.iter().map(|x| x.multiplicity).sum::<usize>();
    let crowded = |list: &[Root], x: &Root| {
        x.multiplicity > 1 || list.iter().any(|y| y.s != x.s && (y.s - x.s).norm() <= GROUP * (1.0 + x.s.norm()))
    };
    let close = |x: &Root, y: &Root| {
        let tol = if crowded(a, x) || crowded(b, y) { 2.0 * GROUP } else { 1e-7 };
        (x.s - y.s).norm() <= tol * (1.0 + x.s.norm())
    };
    total(a) == total(b)
        && a.iter().all(|x| b.iter().any(|y| close(x, y)))
        && b.iter().all(|y| a.iter().any(|x| close(x, y)))
}

/// Roots right of the line from one collocation size: refine, group, count.
fn roots_at(dde: &Dde, n: usize, right_of: f64) -> Result<Vec<Root>, SpectrumError> {
    let approx = collocation::approximate_roots(dde, n).ok_or(SpectrumError::NoConvergence(n))?;
    let radius = 2.0 * dde.root_radius(right_of) + 1.0;
    let margin = 0.1 * (1.0 + right_of.abs());
    // Newton from every approximation in the region; unconverged iterates are
    // kept (a multiple root stalls Newton), and the argument principle below
    // decides what is a root.
    let refined: Vec<(C64, bool)> = approx
        .iter()
        .filter(|mu| mu.re >= right_of - margin && mu.norm() <= radius)
        .map(|&mu| refine::newton(dde, mu))
        .filter(|(s, _)| s.re >= right_of - 1e-3 * (1.0 + s.norm()))
        .collect();
    let groups = group(&refined);
    let mut roots = Vec::with_capacity(groups.len());
    let mut circles: Vec<(C64, f64)> = Vec::new();
    let mut found: Vec<C64> = Vec::new();
    for (i, &(center, converged)) in groups.iter().enumerate() {
        // Iterates stalled around one multiple root can form several groups:
        // the first circle counted them all.
        if circles.iter().any(|(c, r)| (center - c).norm() < *r) {
            continue;
        }
        let scale = 1.0 + center.norm();
        // A converged simple root may have a distinct neighbour arbitrarily
        // close; a stalled group spreads over about GROUP.
        let own = if converged { 1e-6 } else { 3.0 * GROUP };
        let nearest = groups
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, g)| (g.0 - center).norm())
            .chain(approx.iter().map(|mu| (mu - center).norm()).filter(|&r| r > own * scale))
            .fold(f64::INFINITY, f64::min);
        let floor = if converged { 1e-9 } else { 2.0 * GROUP };
        let r = (0.4 * nearest).clamp(floor * scale, 0.05 * scale);
        let Some(moments) = contour::count_around(dde, center, r, &found) else { continue };
        // Distinct roots in the circle, each refined by Newton; multiple
        // ones at the mean of their cluster, exact where Newton stalls. A
        // root inside an earlier circle was listed there.
        let earlier = |s: C64| circles.iter().any(|(c, q)| (s - c).norm() < *q);
        let new: Vec<(C64, usize)> =
            contour::resolve(dde, &moments, 0).into_iter().filter(|(s, _)| !earlier(*s)).collect();
        circles.push((center, moments.radius));
        found.extend(new.iter().map(|(s, _)| *s));
        for (s, multiplicity) in new {
            let residual = refine::residual(dde, s);
            // Roots on the line (to rounding) are listed: they decide marginal cases.
            if s.re >= right_of - ON_LINE * (1.0 + s.norm()) && residual < 1e-6 {
                roots.push(Root { s, multiplicity, residual });
            }
        }
    }
    conjugate_symmetric(&mut roots);
    roots.sort_by(|a, b| b.s.re.total_cmp(&a.s.re).then(b.s.im.total_cmp(&a.s.im)));
    Ok(roots)
}

/// Real equations have conjugate-symmetric spectra: give each pair one real
/// part (so that sorting puts `+i` first) and real roots a zero imaginary part.
fn conjugate_symmetric(roots: &mut [Root]) {
    for i in 0..roots.len() {
        let s = roots[i].s;
        let tol = 1e-9 * (1.0 + s.norm());
        if s.im.abs() <= tol {
            roots[i].s.im = 0.0;
        } else if s.im > 0.0
            && let Some(j) = (0..roots.len()).find(|&j| (roots[j].s - s.conj()).norm() <= tol)
        {
            let re = 0.5 * (s.re + roots[j].s.re);
            roots[i].s.re = re;
            roots[j].s.re = re;
        }
    }
}

/// Relative distance within which a root counts as lying on a line.
const ON_LINE: f64 = 1e-10;

/// Relative radius within which refined iterates count as one root: wider
/// than the `eps^(1/m)` scatter Newton leaves around a root of multiplicity
/// up to about 6.
const GROUP: f64 = 1e-3;

/// Groups Newton iterates that landed on the same root: converged ones
/// (quadratic convergence, so distinct roots stay apart) when they agree to
/// `1e-9` relative, stalled ones (around a multiple root) within `GROUP`.
/// Returns group means, and whether the group holds converged iterates only,
/// rightmost first.
fn group(points: &[(C64, bool)]) -> Vec<(C64, bool)> {
    let mut groups: Vec<(C64, usize, bool)> = Vec::new();
    for &(p, converged) in points {
        let near = |g: &C64, k: usize, c: bool| {
            let radius = if converged && c { 1e-9 } else { GROUP };
            (*g / k as f64 - p).norm() <= radius * (1.0 + p.norm())
        };
        match groups.iter_mut().find(|(g, k, c)| near(g, *k, *c)) {
            Some((g, k, c)) => {
                *g += p;
                *k += 1;
                *c &= converged;
            }
            None => groups.push((p, 1, converged)),
        }
    }
    let mut out: Vec<(C64, bool)> = groups.into_iter().map(|(g, k, c)| (g / k as f64, c)).collect();
    out.sort_by(|a, b| b.0.re.total_cmp(&a.0.re));
    out
}
