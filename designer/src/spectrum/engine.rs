//! The engine of the module overview: approximations from one
//! discretization, Newton on the smallest characteristic matrix, contour
//! integrals for clusters, and the size confirmed by the refined roots.

use nalgebra::DVector;

use super::characteristic::{CharacteristicMatrix, NewtonRoot};
use super::collocation::{Order, Solves, dense_eigenvalues, nodes_for};
use super::dde::{C64, Dde};
use super::{
    DelayEquation, Engine, GROUP, KRYLOV_FROM, ON_LINE, Root, Spectrum, SpectrumError, SpectrumOptions, contour,
    krylov, same_roots,
};

/// A delay equation ready for the engine.
pub(crate) struct Problem {
    dde: Dde,
    delta: CharacteristicMatrix,
}

impl Problem {
    pub fn new(equation: &impl DelayEquation) -> Result<Self, SpectrumError> {
        Ok(Self { dde: equation.first_order()?, delta: equation.characteristic_matrix()? })
    }
}

/// Approximate roots from one discretization.
struct Approximations {
    /// The eigenvalues with `Im >= 0` (to rounding), each with a first guess
    /// of its null vector when the solver gives one.
    values: Vec<(C64, Option<DVector<C64>>)>,
    /// Newton's method from each value, once computed.
    newton: Vec<Option<NewtonRoot>>,
    nodes: usize,
    matrix_size: usize,
    /// Every root in this disc around 0 right of the line the
    /// discretization was made for has an accurate approximation here.
    covers: f64,
    /// A size limit stopped the discretization short of its disc.
    capped: bool,
}

impl Approximations {
    fn new(
        values: Vec<(C64, Option<DVector<C64>>)>,
        nodes: usize,
        matrix_size: usize,
        covers: f64,
        capped: bool,
    ) -> Self {
        let upper: Vec<_> = values.into_iter().filter(|(s, _)| s.im >= -REAL * (1.0 + s.norm())).collect();
        let newton = vec![None; upper.len()];
        Self { values: upper, newton, nodes, matrix_size, covers, capped }
    }

    /// Newton's method from approximation `i`, folded into `Im >= 0`.
    fn refined(&mut self, delta: &CharacteristicMatrix, i: usize) -> &NewtonRoot {
        self.newton[i].get_or_insert_with(|| {
            let (mu, v) = &self.values[i];
            let mut r = delta.newton(*mu, v.as_ref());
            if r.s.im < 0.0 {
                r.s = r.s.conj();
                r.v = r.v.map(|x| x.conj());
            }
            r
        })
    }
}

/// Every characteristic root with real part `>= right_of`.
pub(crate) fn roots_right_of(p: &Problem, right_of: f64, options: &SpectrumOptions) -> Result<Spectrum, SpectrumError> {
    let mut solves = Solves::new(options.injected_failures);
    let approx = approximate(p, right_of, None, options, &mut solves)?;
    confirmed(p, approx, right_of, options, &mut solves)
}

/// The rightmost roots: every root with real part at least `abscissa - window`.
///
/// The first discretization is made for the line `-1.5 window - 0.1` (an
/// abscissa near 0, the usual case of lightly damped structures); Newton from its 64
/// rightmost approximations estimates the abscissa, and the same
/// discretization serves when its disc covers the line that estimate asks
/// for, a new one otherwise.
pub(crate) fn rightmost(p: &Problem, window: f64, options: &SpectrumOptions) -> Result<Spectrum, SpectrumError> {
    let mut solves = Solves::new(options.injected_failures);
    // With room for the estimate's own margin below.
    let guess = -1.5 * window - 0.1;
    let mut approx = approximate(p, guess, None, options, &mut solves)?;
    let mut order: Vec<usize> = (0..approx.values.len()).collect();
    order.sort_by(|&a, &b| approx.values[b].0.re.total_cmp(&approx.values[a].0.re));
    let mut estimate = f64::NEG_INFINITY;
    for &i in order.iter().take(64) {
        let r = approx.refined(&p.delta, i);
        if p.delta.backward_error(r.s, &r.v) < ACCEPT {
            estimate = estimate.max(r.s.re);
        }
    }
    if !estimate.is_finite() {
        estimate = order.first().map_or(0.0, |&i| approx.values[i].0.re);
    }
    // The estimate may be a stalled Newton iterate near a multiple root, off
    // by far more than a simple root would be: search a wider strip, then trim.
    let line = estimate - window - 0.05 * (1.0 + estimate.abs());
    // A discretization already at its size limit would only be made again.
    let same =
        approx.capped && nodes_for(p.delta.root_radius(line), p.dde.tau_max(), options.min_nodes) >= approx.nodes;
    let mut spectrum = if p.delta.root_radius(line) <= approx.covers || same {
        confirmed(p, approx, line, options, &mut solves)?
    } else {
        let approx = approximate(p, line, None, options, &mut solves)?;
        confirmed(p, approx, line, options, &mut solves)?
    };
    let abscissa = spectrum.abscissa();
    if abscissa.is_finite() {
        spectrum.right_of = abscissa - window;
        spectrum.roots.retain(|r| r.s.re >= abscissa - window);
    }
    Ok(spectrum)
}

/// The roots right of `line` from `approx`, with the size confirmed: when an
/// approximation in the disc leads to no root near it, the size grows by
/// half until two sizes agree (or a limit stops it: then unresolved).
fn confirmed(
    p: &Problem,
    mut approx: Approximations,
    line: f64,
    options: &SpectrumOptions,
    solves: &mut Solves,
) -> Result<Spectrum, SpectrumError> {
    let (mut roots, explained) = refine(p, &mut approx, line);
    if explained || approx.capped {
        return Ok(spectrum(roots, line, &approx, !approx.capped));
    }
    loop {
        let bigger = approx.nodes + approx.nodes / 2;
        let mut next = approximate(p, line, Some(bigger), options, solves)?;
        let (next_roots, _) = refine(p, &mut next, line);
        if same_roots(&roots, &next_roots) {
            return Ok(spectrum(next_roots, line, &next, true));
        }
        if next.capped {
            return Ok(spectrum(next_roots, line, &next, false));
        }
        (roots, approx) = (next_roots, next);
    }
}

fn spectrum(roots: Vec<Root>, right_of: f64, approx: &Approximations, resolved: bool) -> Spectrum {
    Spectrum { roots, right_of, nodes: approx.nodes, matrix_size: approx.matrix_size, resolved }
}

/// One discretization for the roots right of `line`: N from the disc that
/// holds them (or `nodes`), dense or Krylov by size, capped by the limits.
fn approximate(
    p: &Problem,
    line: f64,
    nodes: Option<usize>,
    options: &SpectrumOptions,
    solves: &mut Solves,
) -> Result<Approximations, SpectrumError> {
    let d = p.dde.dim();
    let tau = p.dde.tau_max();
    let radius = p.delta.root_radius(line);
    if tau == 0.0 {
        let (values, _) = dense_eigenvalues(&p.dde, 0, Order::FaerFirst, solves)?;
        return Ok(Approximations::new(values.into_iter().map(|s| (s, None)).collect(), 0, d, f64::INFINITY, false));
    }
    let wanted = nodes.unwrap_or_else(|| nodes_for(radius, tau, options.min_nodes));
    let cap = |size: usize| (size / d).saturating_sub(1).max(options.min_nodes);
    let dense_cap = cap(options.max_matrix_size);
    // The operator keeps an N x N matrix.
    let krylov_cap = cap(options.max_operator_size).min(MAX_KRYLOV_NODES);
    // A disc beyond every limit (a huge delay) is left to the capped dense
    // solver, as it holds most of the spectrum anyway.
    let krylov = match options.engine {
        Engine::Krylov => true,
        Engine::Dense | Engine::Baseline => false,
        Engine::Auto => wanted <= krylov_cap && d * (wanted + 1) >= KRYLOV_FROM,
    };
    if krylov {
        let n = wanted.min(krylov_cap);
        // A shift right of the line, off the real axis's special points; its
        // disc holds the disc of `radius` right of the line.
        let offset = 1e-3 * 0.618 * (1.0 + radius);
        let sigma = line.max(0.0) + offset;
        let count = 2 * p.delta.dim() + 8;
        if let Some(ritz) = krylov::eigenvalues_near(&p.dde, n, p.delta.dim(), sigma, radius + offset, count, solves) {
            let values = ritz.into_iter().map(|(s, v)| (s, Some(v))).collect();
            let covers = if n < wanted { radius_covered(n, tau) } else { radius };
            return Ok(Approximations::new(values, n, d * (n + 1), covers, n < wanted));
        }
        // The dense solver takes over where its size allows.
        if d * (wanted.min(dense_cap) + 1) > options.max_matrix_size {
            return Err(SpectrumError::NoConvergence(d * (n + 1)));
        }
    }
    let n = wanted.min(dense_cap);
    let (values, n) = dense_eigenvalues(&p.dde, n, Order::FaerFirst, solves)?;
    let covers = if n < wanted { radius_covered(n, tau) } else { radius };
    Ok(Approximations::new(values.into_iter().map(|s| (s, None)).collect(), n, d * (n + 1), covers, n < wanted))
}

/// The largest disc that `n` collocation intervals resolve (the inverse of
/// [`nodes_for`]).
fn radius_covered(n: usize, tau: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while nodes_for(hi, tau, 0) <= n {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if nodes_for(mid, tau, 0) <= n { lo = mid } else { hi = mid }
    }
    lo
}

/// Newton iterates that landed on one root (see [`refine`]).
struct Group {
    sum: C64,
    members: usize,
    /// Every member converged quadratically.
    simple: bool,
    /// The first member's null vector.
    v: DVector<C64>,
}

impl Group {
    fn center(&self) -> C64 {
        self.sum / self.members as f64
    }
}

/// The roots right of `line` from the approximations, and whether every
/// approximation inside the disc the discretization covers led to a root
/// near it.
///
/// Newton runs from every approximation with `Im >= 0` in the region; the
/// iterates are grouped (converged ones when they agree to `1e-9`
/// relative, stalled ones within [`GROUP`]). A group of one iterate that
/// converged quadratically is a simple root (Newton converges only
/// linearly to a multiple one); any other group is counted and resolved by
/// contour integrals. Roots off the real axis are mirrored.
fn refine(p: &Problem, approx: &mut Approximations, line: f64) -> (Vec<Root>, bool) {
    let radius = 2.0 * p.delta.root_radius(line) + 1.0;
    let margin = 0.1 * (1.0 + line.abs());
    let candidates: Vec<usize> = (0..approx.values.len())
        .filter(|&i| {
            let mu = approx.values[i].0;
            mu.re >= line - margin && mu.norm() <= radius
        })
        .collect();
    for &i in &candidates {
        approx.refined(&p.delta, i);
    }
    let mut landed: Vec<C64> = Vec::new();
    let mut groups: Vec<Group> = Vec::new();
    for &i in &candidates {
        let lonely = separated(p, approx, i);
        let r = approx.refined(&p.delta, i).clone();
        if r.converged {
            landed.push(r.s);
        }
        if r.s.re < line - 1e-3 * (1.0 + r.s.norm()) {
            continue;
        }
        let simple = lonely;
        let near = |g: &Group| {
            let tol = if simple && g.simple { 1e-9 } else { GROUP };
            (g.center() - r.s).norm() <= tol * (1.0 + r.s.norm())
        };
        match groups.iter_mut().find(|g| near(g)) {
            Some(g) => {
                g.sum += r.s;
                g.members += 1;
                g.simple &= simple;
            }
            None => groups.push(Group { sum: r.s, members: 1, simple, v: r.v }),
        }
    }
    groups.sort_by(|a, b| b.center().re.total_cmp(&a.center().re));
    let mut roots: Vec<Root> = Vec::new();
    let mut circles: Vec<(C64, f64)> = Vec::new();
    let mut found: Vec<C64> = Vec::new();
    for (i, g) in groups.iter().enumerate() {
        let center = g.center();
        if circles.iter().any(|(c, r)| (center - c).norm() < *r) {
            continue;
        }
        if g.members == 1 && g.simple {
            let mut residual = p.delta.backward_error(center, &g.v);
            if residual > BORDERLINE {
                residual = residual.min(p.delta.residual(center));
            }
            found.push(center);
            push_root(&mut roots, center, 1, residual, line);
            continue;
        }
        let scale = 1.0 + center.norm();
        // A stalled group spreads over about GROUP.
        let own = if g.simple { 1e-6 } else { 3.0 * GROUP };
        let nearest = groups
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, h)| (h.center() - center).norm())
            .chain(approx.values.iter().map(|(mu, _)| (mu - center).norm()).filter(|&r| r > own * scale))
            .fold(f64::INFINITY, f64::min);
        let floor = if g.simple { 1e-9 } else { 2.0 * GROUP };
        let r = (0.4 * nearest).clamp(floor * scale, 0.05 * scale);
        let Some(moments) = contour::count_around(&p.delta, center, r, &found) else { continue };
        let earlier = |s: C64| {
            circles.iter().any(|(c, q)| (s - c).norm() < *q) || found.iter().any(|f| (s - f).norm() <= 1e-8 * scale)
        };
        // A circle (centered at Im >= 0) that holds a root below the real
        // axis holds its conjugate too, listed by the mirror.
        let upper = |s: &C64| s.im >= -REAL * (1.0 + s.norm());
        let new: Vec<(C64, usize)> =
            contour::resolve(&p.delta, &moments, 0).into_iter().filter(|(s, _)| upper(s) && !earlier(*s)).collect();
        circles.push((center, moments.radius));
        for (s, multiplicity) in new {
            found.push(s);
            push_root(&mut roots, s, multiplicity, p.delta.residual(s), line);
        }
    }
    let explained = candidates.iter().all(|&i| {
        let mu = approx.values[i].0;
        let inside = mu.re >= line - ON_LINE * (1.0 + mu.norm()) && mu.norm() <= approx.covers;
        !inside || landed.iter().chain(&found).any(|s| (s - mu).norm() <= EXPLAINED * (1.0 + mu.norm()))
    });
    (mirrored(roots), explained)
}

/// Whether Newton from approximation `i` found a simple root that no other
/// approximation (or conjugate of one) within [`GROUP`] can be confused
/// with: the neighbour's Newton converged too, to a distinct root, and both
/// approximations lie within a tenth of the two roots' distance of their
/// own root. Otherwise the neighbourhood is left to the contour integrals:
/// a multiple root (whose approximations scatter by `eps^(1/m)`, and where
/// Newton's step can fall below the tolerance in the rounding noise), or
/// roots closer than the approximations can tell apart.
fn separated(p: &Problem, approx: &mut Approximations, i: usize) -> bool {
    let r = approx.refined(&p.delta, i).clone();
    if !r.converged || r.linear {
        return false;
    }
    let mu = approx.values[i].0;
    let scale = 1.0 + mu.norm();
    let tol = GROUP * scale;
    let apart = |mu_a: C64, a: C64, mu_b: C64, b: C64| {
        let d = (a - b).norm();
        d >= 1e-7 * scale && (mu_a - a).norm() <= 0.1 * d && (mu_b - b).norm() <= 0.1 * d
    };
    // The conjugate of a complex approximation close to the real axis.
    if mu.im > REAL * scale && 2.0 * mu.im <= tol && !apart(mu, r.s, mu.conj(), r.s.conj()) {
        return false;
    }
    let neighbours: Vec<usize> = (0..approx.values.len())
        .filter(|&j| {
            let nu = approx.values[j].0;
            j != i && ((nu - mu).norm() <= tol || (nu.conj() - mu).norm() <= tol)
        })
        .collect();
    neighbours.into_iter().all(|j| {
        let nu = approx.values[j].0;
        let q = approx.refined(&p.delta, j).clone();
        // Compare in the half plane of approximation i.
        let (nu, s) = if (nu.conj() - mu).norm() < (nu - mu).norm() { (nu.conj(), q.s.conj()) } else { (nu, q.s) };
        q.converged && apart(mu, r.s, nu, s)
    })
}

/// Lists a root (folded into `Im >= 0`) if it is right of the line (to
/// rounding: roots on the line decide marginal cases) with a small
/// backward error.
fn push_root(roots: &mut Vec<Root>, s: C64, multiplicity: usize, residual: f64, line: f64) {
    let s = if s.im < 0.0 { s.conj() } else { s };
    let duplicate = roots.iter().any(|r| (r.s - s).norm() <= 1e-10 * (1.0 + s.norm()));
    if s.re >= line - ON_LINE * (1.0 + s.norm()) && residual < ACCEPT && !duplicate {
        roots.push(Root { s, multiplicity, residual });
    }
}

/// Real equations have conjugate-symmetric spectra: roots within rounding
/// of the real axis are made real, the others get their conjugates.
/// Rightmost first, then by descending imaginary part.
fn mirrored(roots: Vec<Root>) -> Vec<Root> {
    let mut out = Vec::with_capacity(2 * roots.len());
    for mut r in roots {
        if r.s.im <= REAL * (1.0 + r.s.norm()) {
            r.s.im = 0.0;
            out.push(r);
        } else {
            out.push(r);
            out.push(Root { s: r.s.conj(), ..r });
        }
    }
    out.sort_by(|a, b| b.s.re.total_cmp(&a.s.re).then(b.s.im.total_cmp(&a.s.im)));
    out
}

/// Most collocation intervals of the Krylov operator.
const MAX_KRYLOV_NODES: usize = 2000;

/// Largest backward error of a listed root.
const ACCEPT: f64 = 1e-6;

/// A Newton vector's backward error above this is checked by an SVD.
const BORDERLINE: f64 = 1e-10;

/// Relative distance within which a root is the real axis.
const REAL: f64 = 1e-9;

/// An approximation is explained by a root this close (relative): wider
/// than the `eps^(1/m)` scatter of a multiple root's approximations.
const EXPLAINED: f64 = 1e-2;
