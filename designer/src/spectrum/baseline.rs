//! The previous engine, kept for comparison ([`super::Engine::Baseline`]):
//! dense Chebyshev collocation at sizes growing by half until two sizes
//! agree, Newton's method on the first-order characteristic matrix, a
//! contour integral around every group of refined roots, and residuals from
//! SVDs.

use super::collocation::{Order, Solves, dense_eigenvalues};
use super::contour;
use super::dde::{C64, Dde};
use super::refine;
use super::{GROUP, ON_LINE, Root, Spectrum, SpectrumError, SpectrumOptions, same_roots};

/// Every characteristic root of `dde` with real part `>= right_of`.
pub(crate) fn roots_right_of(dde: &Dde, right_of: f64, options: &SpectrumOptions) -> Result<Spectrum, SpectrumError> {
    check(dde)?;
    let solves = &mut Solves::new(options.injected_failures);
    let d = dde.dim();
    let tau = dde.tau_max();
    if tau == 0.0 {
        let roots = roots_at(dde, 0, right_of, solves)?;
        return Ok(Spectrum { roots, right_of, nodes: 0, matrix_size: d, resolved: true });
    }
    let cap = (options.max_matrix_size / d).saturating_sub(1).max(options.min_nodes);
    let radius = dde.root_radius(right_of);
    let cover = (1.2 * radius * tau).ceil();
    let mut n = if cover.is_finite() { (cover as usize).saturating_add(options.min_nodes) } else { cap };
    n = n.min(cap);
    let mut previous = roots_at(dde, n, right_of, solves)?;
    loop {
        let next_n = (n + n / 2).min(cap);
        if next_n == n {
            return Ok(spectrum(previous, right_of, n, d, false));
        }
        let next = roots_at(dde, next_n, right_of, solves)?;
        if same_roots(&previous, &next) {
            return Ok(spectrum(next, right_of, next_n, d, true));
        }
        (previous, n) = (next, next_n);
    }
}

/// The rightmost characteristic roots: every root with real part at least
/// `abscissa - window`.
pub(crate) fn rightmost(dde: &Dde, window: f64, options: &SpectrumOptions) -> Result<Spectrum, SpectrumError> {
    check(dde)?;
    let d = dde.dim();
    let n = if dde.tau_max() == 0.0 {
        0
    } else {
        let cover = (1.2 * dde.root_radius(0.0) * dde.tau_max()).ceil() as usize;
        (cover + options.min_nodes).min((options.max_matrix_size / d).saturating_sub(1))
    };
    let (mut approx, _) = dense_eigenvalues(dde, n, Order::Baseline, &mut Solves::new(options.injected_failures))?;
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

/// Roots right of the line from one collocation size: refine, group, count.
fn roots_at(dde: &Dde, n: usize, right_of: f64, solves: &mut Solves) -> Result<Vec<Root>, SpectrumError> {
    let (approx, _) = dense_eigenvalues(dde, n, Order::Baseline, solves)?;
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
