//! The rightmost characteristic root as the delay varies (Liu & Hu 2008,
//! §4.2, Fig. 6), and the delay that pushes it furthest left.
//!
//! For `M q'' + C q' + K q + K_d q(t - tau) = 0` the spectral abscissa
//! `alpha(tau) = max { Re s : det Delta(s, tau) = 0 }`, with
//! `Delta(s, tau) = M s^2 + C s + K + K_d e^{-s tau}`, is followed along a
//! grid of delays by continuation: every root within a window of the
//! abscissa is carried from one delay to the next by Newton's method on the
//! exact `det Delta(s, tau)`, and a global computation by
//! [`crate::spectrum::rightmost`] checks the tracked set regularly and
//! whenever it looks unreliable. Every reported abscissa is the real part
//! of a converged root of the exact equation, never of an approximation.
//!
//! ```
//! use designer::closed_loop::DelayedSecondOrder;
//! use designer::sweep::{SweepOptions, tau_sweep};
//! use nalgebra::DMatrix;
//! // The PDP mode q'' + 6 q - 3 q(t - tau) = 0: stable for small tau > 0.
//! let one = |v: f64| DMatrix::from_element(1, 1, v);
//! let mode = DelayedSecondOrder { mass: one(1.0), damping: one(0.0), stiffness: one(6.0),
//!     delayed_stiffness: one(-3.0), tau: 0.0 };
//! let taus: Vec<f64> = (0..=20).map(|i| 0.05 * i as f64).collect();
//! let sweep = tau_sweep(&mode, &taus, &SweepOptions::default()).unwrap();
//! assert!(sweep.points[0].abscissa.abs() < 1e-12); // tau = 0: s = ±i sqrt(3)
//! assert!(sweep.points[10].abscissa < 0.0);
//! ```

use nalgebra::DMatrix;

use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::{C64, Dde, Spectrum, SpectrumError, SpectrumOptions, rightmost};

/// One delay of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// The delay tau, s.
    pub tau: f64,
    /// The spectral abscissa `alpha(tau)`, 1/s.
    pub abscissa: f64,
    /// A root with real part `alpha(tau)` and `Im >= 0`.
    pub rightmost: C64,
}

/// The spectral abscissa along a grid of delays (Fig. 6).
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// One point per grid delay, in grid order.
    pub points: Vec<SweepPoint>,
    /// How many global computations by `rightmost()` were made.
    pub global_checks: usize,
    /// How many times a global check found a root right of every continued
    /// root, i.e. one that continuation had missed.
    pub corrections: usize,
}

/// Settings of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepOptions {
    /// A global check at least every this many grid points (default 10).
    pub check_every: usize,
    /// Roots with real part `>= alpha - window` are tracked (default 1.0, 1/s).
    pub window: f64,
    /// Limits of the exact spectrum engine used by the checks.
    pub spectrum: SpectrumOptions,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self { check_every: 10, window: 1.0, spectrum: SpectrumOptions::default() }
    }
}

/// Why a sweep could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The grid is empty, not strictly ascending, or has a negative or non-finite delay.
    #[error("the delay grid must be non-empty, strictly ascending, finite and >= 0")]
    BadGrid,
    /// `check_every` is 0 or `window` is not a positive finite number.
    #[error("check_every must be >= 1 and window positive and finite")]
    BadOptions,
    /// The interval of [`best_tau`] is not `0 <= lo < hi < inf`.
    #[error("the delay interval ({lo}, {hi}) must satisfy 0 <= lo < hi < inf")]
    BadInterval {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// The mass matrix is singular or the matrices do not have matching shapes.
    #[error("the mass matrix is singular or the matrices do not match in shape")]
    BadSystem,
    /// The spectrum engine failed at this delay (after [`NODE_RETRIES`] retries).
    #[error("the spectrum at tau = {tau} could not be computed: {source}")]
    Spectrum {
        /// The delay.
        tau: f64,
        /// The engine's error.
        source: SpectrumError,
    },
    /// The spectrum engine hit its size limit, or found no root, at this delay.
    #[error("the rightmost roots at tau = {tau} are not resolved (raise max_matrix_size)")]
    Unresolved {
        /// The delay.
        tau: f64,
    },
}

/// `alpha(tau)` on the grid `taus` (strictly ascending, `>= 0`; the
/// system's own `tau` is ignored), by continuation of the rightmost roots
/// of `det(M s^2 + C s + K + K_d e^{-s tau}) = 0` (§4.2, Fig. 6).
///
/// At each delay every tracked root (all roots within `options.window` of
/// the abscissa, conjugates included) is predicted by its secant velocity
/// and corrected by Newton on the exact `det Delta(s, tau)`. A global check
/// by `rightmost()` is made at the first and last point, at least every
/// `check_every` points, and whenever the tracked set looks unreliable: a
/// Newton failure or a step far off the prediction, two tracked roots
/// merging (closer than `1e-3 (1 + |s|)` or than three steps of their
/// motion), or the abscissa jumping off its linear extrapolation by more
/// than half its last change. A check replaces the tracked set by its own
/// roots (a reported multiple root first split by Newton into the simple
/// roots it may stand for); when its abscissa exceeds the continued one, a
/// correction is counted and the missed root is continued backwards to the
/// previous check, raising any point it is right of. Every abscissa is the
/// real part of a root of the exact equation, so an error can only be an
/// underestimate. `tau = 0` is allowed (an ODE: `K_d` adds to `K`).
pub fn tau_sweep(system: &DelayedSecondOrder, taus: &[f64], options: &SweepOptions) -> Result<Sweep, SweepError> {
    let ascending = taus.windows(2).all(|w| w[0] < w[1]);
    if taus.is_empty() || !ascending || !taus.iter().all(|t| t.is_finite() && *t >= 0.0) {
        return Err(SweepError::BadGrid);
    }
    if options.check_every == 0 || !(options.window.is_finite() && options.window > 0.0) {
        return Err(SweepError::BadOptions);
    }
    let delta = Characteristic::new(system)?;
    let mut sweep = Sweep { points: Vec::with_capacity(taus.len()), global_checks: 0, corrections: 0 };
    let mut tracked: Vec<Track> = Vec::new();
    let mut last_check = 0;
    for (i, &tau) in taus.iter().enumerate() {
        let continued = if i == 0 { None } else { delta.continue_roots(&tracked, tau, tau - taus[i - 1]) };
        let due = i == 0 || i + 1 == taus.len() || i - last_check >= options.check_every;
        tracked = match continued {
            Some(c) if !due && !jumped(&sweep.points, tau, abscissa(&c)) => c,
            continued => {
                let checked = global(system, &delta, tau, options)?;
                sweep.global_checks += 1;
                let continued_alpha = continued.as_deref().map_or(f64::NEG_INFINITY, abscissa);
                let alpha = abscissa(&checked);
                let missed = alpha > continued_alpha + 1e-9 * (1.0 + alpha.abs());
                // Continue the check's leading roots back to the previous
                // check: a root continuation missed there raises those points.
                let mut raised = false;
                if i > 0 && missed {
                    let since = &mut sweep.points[last_check + 1..];
                    for t in checked.iter().filter(|t| t.s.re > continued_alpha) {
                        raised |= delta.backfill(since, t.s, options.window);
                    }
                }
                if i > 0 && ((missed && continued.is_some()) || raised) {
                    sweep.corrections += 1;
                }
                last_check = i;
                inherit_velocities(checked, continued.as_deref().unwrap_or_default())
            }
        };
        sweep.points.push(point(tau, &tracked));
    }
    Ok(sweep)
}

/// The check's roots, each with the velocity of the continued root it
/// coincides with (if any), so that prediction goes on across checks.
fn inherit_velocities(checked: Vec<Track>, continued: &[Track]) -> Vec<Track> {
    checked
        .into_iter()
        .map(|t| {
            let same = continued.iter().find(|c| (c.s - t.s).norm() <= 1e-8 * (1.0 + t.s.norm()));
            Track { velocity: same.and_then(|c| c.velocity), ..t }
        })
        .collect()
}

/// The delay in `[lo, hi]` that minimizes `alpha(tau)`, and `alpha` there
/// (the paper's choice tau = 0.14 s in §4.2): the best points of a
/// [`BEST_TAU_GRID`]-point sweep, each local minimum of the grid refined by
/// golden-section search on the exact abscissa from `rightmost()` (robust
/// where `alpha` is not smooth: where two root branches cross it has a
/// kink, and where a complex pair meets the real axis, as at the optimum of
/// the paper's DIP design, a square-root cusp). `lo` and `hi` are included.
pub fn best_tau(
    system: &DelayedSecondOrder,
    lo: f64,
    hi: f64,
    options: &SweepOptions,
) -> Result<(f64, f64), SweepError> {
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        return Err(SweepError::BadInterval { lo, hi });
    }
    let n = BEST_TAU_GRID;
    let taus: Vec<f64> = (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect();
    let points = tau_sweep(system, &taus, options)?.points;
    let mut best = (f64::NAN, f64::INFINITY);
    for (i, p) in points.iter().enumerate() {
        if p.abscissa < best.1 {
            best = (p.tau, p.abscissa);
        }
        let left = points[i.saturating_sub(1)];
        let right = points[(i + 1).min(n - 1)];
        if p.abscissa <= left.abscissa && p.abscissa <= right.abscissa {
            let refined = golden(|t| exact_abscissa(system, t, options), left.tau, right.tau)?;
            if refined.1 < best.1 {
                best = refined;
            }
        }
    }
    Ok(best)
}

/// Grid size of the sweep that [`best_tau`] refines.
pub const BEST_TAU_GRID: usize = 101;

/// Golden-section search for the minimum of `f` on `[a, b]`, to a bracket
/// of `1e-11 (1 + |t|)`; returns the best point evaluated.
fn golden(f: impl Fn(f64) -> Result<f64, SweepError>, mut a: f64, mut b: f64) -> Result<(f64, f64), SweepError> {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    while b - a > 1e-11 * (1.0 + b.abs()) {
        if fc <= fd {
            (b, d, fd) = (d, c, fc);
            c = b - r * (b - a);
            fc = f(c)?;
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + r * (b - a);
            fd = f(d)?;
        }
    }
    Ok(if fc <= fd { (c, fc) } else { (d, fd) })
}

fn exact_abscissa(system: &DelayedSecondOrder, tau: f64, options: &SweepOptions) -> Result<f64, SweepError> {
    Ok(abscissa(&global(system, &Characteristic::new(system)?, tau, options)?))
}

/// A tracked root, its velocity `ds/dtau` (unknown right after a check),
/// and an offset of the next Newton seed (non-zero for the copies of a
/// multiple root).
#[derive(Debug, Clone, Copy)]
struct Track {
    s: C64,
    velocity: Option<C64>,
    offset: C64,
}

fn abscissa(roots: &[Track]) -> f64 {
    roots.iter().map(|t| t.s.re).fold(f64::NEG_INFINITY, f64::max)
}

fn point(tau: f64, roots: &[Track]) -> SweepPoint {
    let s = roots.iter().map(|t| t.s).fold(C64::new(f64::NEG_INFINITY, 0.0), |a, b| if b.re > a.re { b } else { a });
    SweepPoint { tau, abscissa: s.re, rightmost: if s.im < 0.0 { s.conj() } else { s } }
}

/// The global check: every root within the window of the exact abscissa,
/// each repeated by its multiplicity. The engine reports distinct roots
/// closer than about `1e-3 (1 + |s|)` as one multiple root at their mean
/// (near a collision of two real roots that understates the abscissa by up
/// to half their distance), so each multiple root is first split by Newton
/// ([`Characteristic::split`]). Copies of a genuine multiple root get seed
/// offsets so continuation can follow the roots it splits into.
fn global(
    system: &DelayedSecondOrder,
    delta: &Characteristic,
    tau: f64,
    options: &SweepOptions,
) -> Result<Vec<Track>, SweepError> {
    let dde = DelayedSecondOrder { tau, ..system.clone() }.to_dde().map_err(|_| SweepError::BadSystem)?;
    let spectrum = retried_rightmost(&dde, tau, options)?;
    if !spectrum.resolved || spectrum.roots.is_empty() {
        return Err(SweepError::Unresolved { tau });
    }
    let mut roots = Vec::new();
    for r in &spectrum.roots {
        let m = r.multiplicity;
        let split = if m > 1 { delta.split(r.s, m, tau) } else { None };
        match split {
            Some(simple) => {
                roots.extend(simple.into_iter().map(|s| Track { s, velocity: None, offset: C64::new(0.0, 0.0) }))
            }
            None => roots.extend((0..m).map(|k| {
                let offset = if m == 1 { 0.0 } else { 1e-6 * (1.0 + r.s.norm()) };
                let angle = 0.5 + std::f64::consts::TAU * k as f64 / m as f64;
                Track { s: r.s, velocity: None, offset: C64::from_polar(offset, angle) }
            })),
        }
    }
    Ok(roots)
}

/// `rightmost()`, retried with one more collocation node (up to
/// [`NODE_RETRIES`] times) when the engine's QR iteration does not converge,
/// which happens for isolated collocation sizes.
fn retried_rightmost(dde: &Dde, tau: f64, options: &SweepOptions) -> Result<Spectrum, SweepError> {
    let mut spectrum = options.spectrum;
    loop {
        match rightmost(dde, options.window, &spectrum) {
            Err(SpectrumError::NoConvergence(_)) if spectrum.min_nodes < options.spectrum.min_nodes + NODE_RETRIES => {
                spectrum.min_nodes += 1;
            }
            result => return result.map_err(|source| SweepError::Spectrum { tau, source }),
        }
    }
}

/// Retries of a global check with more collocation nodes.
pub const NODE_RETRIES: usize = 4;

/// True when `alpha` at `tau` is off the linear extrapolation of the last
/// two points by more than half the extrapolated change plus `1e-6 (1 + |alpha|)`.
fn jumped(points: &[SweepPoint], tau: f64, alpha: f64) -> bool {
    let [.., a, b] = points else { return false };
    let change = (b.abscissa - a.abscissa) / (b.tau - a.tau) * (tau - b.tau);
    (alpha - b.abscissa - change).abs() > 0.5 * change.abs() + 1e-6 * (1.0 + b.abscissa.abs())
}

/// `Delta(s, tau) = M s^2 + C s + K + K_d e^{-s tau}` (n x n), with `M`, `C`, `K`, `K_d` complexified.
struct Characteristic {
    mass: DMatrix<C64>,
    damping: DMatrix<C64>,
    stiffness: DMatrix<C64>,
    delayed: DMatrix<C64>,
}

impl Characteristic {
    fn new(system: &DelayedSecondOrder) -> Result<Self, SweepError> {
        let n = system.mass.nrows();
        let matrices = [&system.mass, &system.damping, &system.stiffness, &system.delayed_stiffness];
        if n == 0 || matrices.iter().any(|m| m.shape() != (n, n)) {
            return Err(SweepError::BadSystem);
        }
        let c = |m: &DMatrix<f64>| m.map(C64::from);
        Ok(Self {
            mass: c(&system.mass),
            damping: c(&system.damping),
            stiffness: c(&system.stiffness),
            delayed: c(&system.delayed_stiffness),
        })
    }

    /// `Delta(s, tau)` and `dDelta/ds = 2 M s + C - tau K_d e^{-s tau}`.
    fn at(&self, s: C64, tau: f64) -> (DMatrix<C64>, DMatrix<C64>) {
        let e = (-s * tau).exp();
        let delta = &self.mass * (s * s) + &self.damping * s + &self.stiffness + &self.delayed * e;
        let slope = &self.mass * (s * 2.0) + &self.damping - &self.delayed * (e * tau);
        (delta, slope)
    }

    /// Newton on `det Delta(s, tau)`, `s <- s - 1 / tr(Delta^-1 dDelta/ds)`,
    /// with steps capped at `0.5 (1 + |s|)`; `None` unless the step falls
    /// below `1e-13 (1 + |s|)` within 50 iterations (a multiple root stalls).
    fn newton(&self, s0: C64, tau: f64) -> Option<C64> {
        let mut s = s0;
        for _ in 0..50 {
            let (delta, slope) = self.at(s, tau);
            let Some(x) = delta.lu().solve(&slope) else {
                return Some(s);
            };
            let mut step = x.trace().inv();
            if !(step.re.is_finite() && step.im.is_finite()) {
                return None;
            }
            let limit = 0.5 * (1.0 + s.norm());
            if step.norm() > limit {
                step *= limit / step.norm();
            }
            s -= step;
            if step.norm() <= 1e-13 * (1.0 + s.norm()) {
                return Some(s);
            }
        }
        None
    }

    /// Every tracked root carried over a delay step `h`, or `None` when the
    /// set looks unreliable (a Newton failure, a correction larger than a
    /// third of the distance to the nearest other root, or two roots merging).
    fn continue_roots(&self, tracked: &[Track], tau: f64, h: f64) -> Option<Vec<Track>> {
        let mut out = Vec::with_capacity(tracked.len());
        for (i, t) in tracked.iter().enumerate() {
            let predicted = t.s + t.offset + t.velocity.unwrap_or_default() * h;
            let nearest = tracked
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, u)| (u.s - t.s).norm())
                .fold(f64::INFINITY, f64::min);
            let s = self.newton(predicted, tau)?;
            if (s - predicted).norm() > (nearest / 3.0).min(0.5 * (1.0 + t.s.norm())) {
                return None;
            }
            out.push(Track { s, velocity: Some((s - t.s) / h), offset: C64::new(0.0, 0.0) });
        }
        let merging = out.iter().enumerate().any(|(i, a)| {
            out[i + 1..].iter().any(|b| {
                let motion = 3.0 * h * (a.velocity.unwrap_or_default().norm() + b.velocity.unwrap_or_default().norm());
                (a.s - b.s).norm() < motion.max(1e-3 * (1.0 + a.s.norm()))
            })
        });
        (!merging).then_some(out)
    }

    /// `m` distinct simple roots near a reported `m`-fold root `c`, if Newton
    /// from seeds around `c` (8 directions at distances `1e-2`, `1e-3`,
    /// `1e-4` times `1 + |c|`) converges to at least `m` distinct roots
    /// within `0.05 (1 + |c|)` (the engine's largest counting circle); the
    /// `m` nearest are returned; roots closer than `1e-7 (1 + |c|)` count as
    /// one (Newton's scatter around a multiple root is about `sqrt(eps)`).
    /// `None` for a genuine multiple root, where the engine's mean is the
    /// accurate answer.
    fn split(&self, c: C64, m: usize, tau: f64) -> Option<Vec<C64>> {
        let scale = 1.0 + c.norm();
        let mut found: Vec<C64> = Vec::new();
        for rho in [1e-2, 1e-3, 1e-4] {
            for k in 0..8 {
                let seed = c + C64::from_polar(rho * scale, 0.3 + std::f64::consts::TAU * k as f64 / 8.0);
                let Some(s) = self.newton(seed, tau) else { continue };
                if (s - c).norm() <= 0.05 * scale && found.iter().all(|f| (f - s).norm() > 1e-7 * scale) {
                    found.push(s);
                }
            }
        }
        found.sort_by(|a, b| (a - c).norm().total_cmp(&(b - c).norm()));
        (found.len() >= m).then(|| found.into_iter().take(m).collect())
    }

    /// Continues the root `s` (exact at the delay after `points`) backwards
    /// over `points`, raising each point it is right of; stops at a Newton
    /// failure or once the root is a window left of the abscissa. True when
    /// some point was raised.
    fn backfill(&self, points: &mut [SweepPoint], mut s: C64, window: f64) -> bool {
        let mut raised = false;
        for p in points.iter_mut().rev() {
            let Some(next) = self.newton(s, p.tau) else { break };
            s = next;
            if s.re > p.abscissa + 1e-10 * (1.0 + p.abscissa.abs()) {
                *p = SweepPoint { tau: p.tau, abscissa: s.re, rightmost: if s.im < 0.0 { s.conj() } else { s } };
                raised = true;
            } else if s.re < p.abscissa - window {
                break;
            }
        }
        raised
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mode(k: f64, kd: f64) -> DelayedSecondOrder {
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        DelayedSecondOrder {
            mass: one(1.0),
            damping: one(0.0),
            stiffness: one(k),
            delayed_stiffness: one(kd),
            tau: 0.0,
        }
    }

    #[test]
    fn sweep_golden_section_finds_a_cusp_minimum() {
        let (t, f) = golden(|t| Ok((t - 0.3).abs().sqrt()), 0.0, 1.0).expect("golden");
        assert!((t - 0.3).abs() < 1e-10 && f < 1e-5, "{t} {f}");
    }

    #[test]
    fn sweep_jump_detection() {
        let p = |tau: f64, abscissa: f64| SweepPoint { tau, abscissa, rightmost: C64::new(abscissa, 0.0) };
        let points = [p(0.0, 0.0), p(0.1, -0.1)];
        assert!(!jumped(&points, 0.2, -0.2));
        assert!(jumped(&points, 0.2, -0.5));
        assert!(jumped(&points, 0.2, 0.0));
    }

    #[test]
    fn sweep_newton_and_split_on_a_scalar_mode() {
        // q'' + 6 q - 3 q(t - 0.8) = 0: O11's rightmost root.
        let delta = Characteristic::new(&mode(6.0, -3.0)).expect("system");
        let exact = C64::new(-0.43115460954489, 3.07985615162920);
        let s = delta.newton(exact + C64::new(0.05, -0.05), 0.8).expect("newton");
        assert!((s - exact).norm() < 1e-12, "{s}");
        // Two real roots 2e-3 apart, s^2 + 2 s + (1 - 1e-6) = 0 (an ODE), reported as one double root.
        let close = DelayedSecondOrder { damping: DMatrix::from_element(1, 1, 2.0), ..mode(1.0 - 1e-6, 0.0) };
        let split = Characteristic::new(&close).expect("system").split(C64::new(-1.0, 0.0), 2, 0.0).expect("split");
        let mut re: Vec<f64> = split.iter().map(|s| s.re).collect();
        re.sort_by(f64::total_cmp);
        assert!((re[0] + 1.001).abs() < 1e-12 && (re[1] + 0.999).abs() < 1e-12, "{split:?}");
        // A genuine double root, s^2 + 2 s + 1: Newton stalls, no split.
        let double = DelayedSecondOrder { damping: DMatrix::from_element(1, 1, 2.0), ..mode(1.0, 0.0) };
        assert_eq!(Characteristic::new(&double).expect("system").split(C64::new(-1.0, 0.0), 2, 0.0), None);
    }
}
