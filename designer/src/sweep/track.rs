//! Continuation of the rightmost roots from one delay to the next, the
//! certificate of each point, and the checks by the collocation engine.

use nalgebra::DVector;

use super::{Certification, Sweep, SweepError, SweepOptions, SweepPoint, check_grid};
use crate::closed_loop::DelayedSecondOrder;
use crate::spectrum::{C64, CharacteristicMatrix, DelayEquation, count_right_of, rightmost};

/// A tracked root with `Im >= 0` (its conjugate is a root too), its velocity
/// `ds/dtau` (unknown right after a check), an offset of the next Newton
/// seed (non-zero for the copies of a multiple root), and its null vector.
#[derive(Debug, Clone)]
pub(super) struct Track {
    pub s: C64,
    velocity: Option<C64>,
    offset: C64,
    v: Option<DVector<C64>>,
}

impl Track {
    fn new(s: C64) -> Self {
        Self { s: fold(s), velocity: None, offset: C64::new(0.0, 0.0), v: None }
    }

    /// How many roots it stands for: itself, and its conjugate unless real.
    fn weight(&self) -> usize {
        if self.is_real() { 1 } else { 2 }
    }

    /// On the real axis (to `1e-10` relative).
    pub fn is_real(&self) -> bool {
        is_real(self.s)
    }
}

fn is_real(s: C64) -> bool {
    s.im.abs() <= 1e-10 * (1.0 + s.norm())
}

/// The conjugate with `Im >= 0`.
fn fold(s: C64) -> C64 {
    if s.im < 0.0 { s.conj() } else { s }
}

pub(super) fn abscissa(roots: &[Track]) -> f64 {
    roots.iter().map(|t| t.s.re).fold(f64::NEG_INFINITY, f64::max)
}

fn point(tau: f64, roots: &[Track]) -> SweepPoint {
    let s = roots.iter().map(|t| t.s).fold(C64::new(f64::NEG_INFINITY, 0.0), |a, b| if b.re > a.re { b } else { a });
    SweepPoint { tau, abscissa: s.re, rightmost: s }
}

/// Why continuation stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Failure {
    /// Newton failed, or went far from its prediction.
    Step,
    /// Two roots are merging.
    Merging,
}

/// What a certificate says of a continued set.
enum Verdict {
    /// The count agrees; the roots right of the line it used.
    Complete(Vec<Track>),
    /// The count disagrees: a root was missed, or two tracks found one.
    Incomplete,
    /// The count could not be made (a root on its path).
    Unknown,
}

/// The system and its characteristic matrix, delay by delay.
pub(super) struct Tracker<'a> {
    system: &'a DelayedSecondOrder,
    /// `M s^2 + C s + K + K_d e^{-s tau}` (for some tau: see [`Self::at`]).
    delta: CharacteristicMatrix,
    options: &'a SweepOptions,
    checks: usize,
    corrections: usize,
}

impl<'a> Tracker<'a> {
    pub fn new(system: &'a DelayedSecondOrder, options: &'a SweepOptions) -> Result<Self, SweepError> {
        let delayed = vec![(1.0, system.delayed_stiffness.clone())];
        let check = DelayedSecondOrder { tau: 1.0, ..system.clone() };
        check.first_order().map_err(|_| SweepError::BadSystem)?;
        let delta = CharacteristicMatrix::second_order(&system.mass, &system.damping, &system.stiffness, delayed)
            .map_err(|_| SweepError::BadSystem)?;
        Ok(Self { system, delta, options, checks: 0, corrections: 0 })
    }

    /// How many spectra the collocation engine computed.
    pub fn checks(&self) -> usize {
        self.checks
    }

    /// `Delta(s, tau)` (the delayed term kept at `tau = 0`, where `e^0 = 1`).
    fn at(&self, tau: f64) -> CharacteristicMatrix {
        self.delta.with_delays(&[tau]).unwrap_or_else(|| self.delta.clone())
    }

    /// The sweep over `taus`, and the roots tracked at each point.
    pub fn sweep(
        system: &DelayedSecondOrder,
        taus: &[f64],
        options: &SweepOptions,
    ) -> Result<(Sweep, Vec<Vec<Track>>), SweepError> {
        check_grid(taus, options)?;
        let mut me = Tracker::new(system, options)?;
        let mut points: Vec<SweepPoint> = Vec::with_capacity(taus.len());
        let mut history: Vec<Vec<Track>> = Vec::with_capacity(taus.len());
        let mut tracked: Vec<Track> = Vec::new();
        let mut last_check = 0;
        for (i, &tau) in taus.iter().enumerate() {
            // Counted, roots merging show as a disagreement of the count; the
            // periodic sweep has no count and watches for them.
            let merging = match options.certification {
                Certification::Count => DUPLICATE,
                Certification::Periodic(_) => MERGING,
            };
            let continued = if i == 0 { None } else { me.advance(&tracked, taus[i - 1], tau, merging) };
            tracked = match options.certification {
                Certification::Count => me.certified(continued, tau)?,
                Certification::Periodic(every) => {
                    let due = i == 0 || i + 1 == taus.len() || i - last_check >= every;
                    match continued {
                        Some(c) if !due && !jumped(&points, tau, abscissa(&c)) => c,
                        continued => {
                            let checked = me.periodic_check(continued.as_deref(), &mut points[last_check..], tau)?;
                            last_check = i;
                            checked
                        }
                    }
                }
            };
            points.push(point(tau, &tracked));
            history.push(tracked.clone());
        }
        let sweep = Sweep { points, zero_crossings: Vec::new(), global_checks: me.checks, corrections: me.corrections };
        Ok((sweep, history))
    }

    /// The continued roots if the count agrees with them, else the check's.
    fn certified(&mut self, continued: Option<Vec<Track>>, tau: f64) -> Result<Vec<Track>, SweepError> {
        if let Some(c) = &continued {
            match self.certify(c, tau) {
                Verdict::Complete(roots) => return Ok(roots),
                Verdict::Incomplete => self.corrections += 1,
                Verdict::Unknown => {}
            }
        }
        let checked = self.global(tau)?;
        Ok(inherit_velocities(checked, continued.as_deref().unwrap_or_default()))
    }

    /// Whether the argument principle agrees with `tracks` at `tau`.
    pub fn certifies(&self, tracks: &[Track], tau: f64) -> bool {
        matches!(self.certify(tracks, tau), Verdict::Complete(_))
    }

    /// The count of the argument principle right of the window's line
    /// (moved off any tracked root) against the tracked roots right of it.
    fn certify(&self, tracks: &[Track], tau: f64) -> Verdict {
        let window = self.options.window;
        let mut line = abscissa(tracks) - window;
        let clear = 0.01 * window;
        for _ in 0..8 {
            if !tracks.iter().any(|t| (t.s.re - line).abs() < clear) {
                break;
            }
            line -= 2.0 * clear;
        }
        let inside: Vec<Track> = tracks.iter().filter(|t| t.s.re > line).cloned().collect();
        let expected: usize = inside.iter().map(Track::weight).sum();
        match count_right_of(&self.at(tau), line) {
            Some(count) if count == expected => Verdict::Complete(inside),
            Some(_) => Verdict::Incomplete,
            None => Verdict::Unknown,
        }
    }

    /// The check of the periodic sweep: the engine's roots, and when one is
    /// right of every continued root, it is continued back over the points
    /// since the previous check, raising any it is right of.
    fn periodic_check(
        &mut self,
        continued: Option<&[Track]>,
        since: &mut [SweepPoint],
        tau: f64,
    ) -> Result<Vec<Track>, SweepError> {
        let checked = self.global(tau)?;
        let continued_alpha = continued.map_or(f64::NEG_INFINITY, abscissa);
        let alpha = abscissa(&checked);
        let missed = alpha > continued_alpha + 1e-9 * (1.0 + alpha.abs());
        let mut raised = false;
        if missed && !since.is_empty() {
            let after_check = &mut since[1..];
            for t in checked.iter().filter(|t| t.s.re > continued_alpha) {
                raised |= self.backfill(after_check, t.s);
            }
        }
        if !since.is_empty() && ((missed && continued.is_some()) || raised) {
            self.corrections += 1;
        }
        Ok(inherit_velocities(checked, continued.unwrap_or_default()))
    }

    /// The check by the collocation engine: every root within the window
    /// of the exact abscissa with `Im >= 0`, each repeated by its
    /// multiplicity. The engine reports distinct roots closer than about
    /// `1e-3 (1 + |s|)` as one multiple root at their mean (near a
    /// collision of two real roots that understates the abscissa by up to
    /// half their distance), so each multiple root is first split by Newton
    /// ([`Self::split`]). Copies of a genuine multiple root get seed offsets
    /// so continuation can follow the roots it splits into.
    pub fn global(&mut self, tau: f64) -> Result<Vec<Track>, SweepError> {
        self.checks += 1;
        let at = DelayedSecondOrder { tau, ..self.system.clone() };
        let spectrum = rightmost(&at, self.options.window, &self.options.spectrum)
            .map_err(|source| SweepError::Spectrum { tau, source })?;
        if !spectrum.resolved || spectrum.roots.is_empty() {
            return Err(SweepError::Unresolved { tau });
        }
        let mut roots = Vec::new();
        for r in spectrum.roots.iter().filter(|r| r.s.im >= 0.0) {
            let m = r.multiplicity;
            let split = if m > 1 { self.split(r.s, m, tau) } else { None };
            match split {
                Some(simple) => roots.extend(simple.into_iter().map(Track::new)),
                None => roots.extend((0..m).map(|k| {
                    let offset = if m == 1 { 0.0 } else { 1e-6 * (1.0 + r.s.norm()) };
                    let angle = 0.5 + std::f64::consts::PI * k as f64 / m as f64;
                    Track { offset: C64::from_polar(offset, angle), ..Track::new(r.s) }
                })),
            }
        }
        Ok(roots)
    }

    /// Distinct simple roots near a reported `m`-fold root `c` (with `Im >=
    /// 0`) that stand for m roots with their conjugates, if Newton from
    /// seeds around `c` (8 directions at distances `1e-2`, `1e-3`, `1e-4`
    /// times `1 + |c|`) converges to such roots within `0.05 (1 + |c|)`
    /// (the engine's largest counting circle), the nearest first; roots
    /// closer than `1e-7 (1 + |c|)` count as one (Newton's scatter around a
    /// multiple root is about `sqrt(eps)`). `None` for a genuine multiple
    /// root, where the engine's mean is the accurate answer.
    fn split(&self, c: C64, m: usize, tau: f64) -> Option<Vec<C64>> {
        let delta = self.at(tau);
        let scale = 1.0 + c.norm();
        let mut found: Vec<C64> = Vec::new();
        for rho in [1e-2, 1e-3, 1e-4] {
            for k in 0..8 {
                let seed = c + C64::from_polar(rho * scale, 0.3 + std::f64::consts::TAU * k as f64 / 8.0);
                let r = delta.newton(seed, None);
                let s = fold(r.s);
                let new = found.iter().all(|f| (f - s).norm() > 1e-7 * scale);
                if r.converged && !r.linear && (s - c).norm() <= 0.05 * scale && new {
                    found.push(s);
                }
            }
        }
        found.sort_by(|a, b| (a - c).norm().total_cmp(&(b - c).norm()));
        let mut weight = 0;
        let mut out = Vec::new();
        for s in found {
            if weight >= m {
                break;
            }
            weight += Track::new(s).weight();
            out.push(s);
        }
        (weight == m).then_some(out)
    }

    /// The tracked roots at `from` carried to `to`, in halved steps where a
    /// whole one fails (down to a sixteenth): roots that move fast or crowd
    /// together are followed before the engine is called. Roots merging
    /// end it at once (smaller steps do not part them).
    pub fn advance(&self, tracked: &[Track], from: f64, to: f64, merging: f64) -> Option<Vec<Track>> {
        self.halving(tracked, from, to, merging, 0).ok()
    }

    fn halving(
        &self,
        tracked: &[Track],
        from: f64,
        to: f64,
        merging: f64,
        depth: usize,
    ) -> Result<Vec<Track>, Failure> {
        match self.continue_roots(tracked, to, to - from, merging) {
            Err(Failure::Step) if depth < 4 => {
                let mid = 0.5 * (from + to);
                let half = self.halving(tracked, from, mid, merging, depth + 1)?;
                self.halving(&half, mid, to, merging, depth + 1)
            }
            result => result,
        }
    }

    /// Every tracked root carried over a delay step `h`, or why the set
    /// looks unreliable: a Newton failure or a correction larger than a
    /// third of the distance to the nearest other root or conjugate
    /// ([`Failure::Step`]), or two roots merging: closer than `merging (1 +
    /// |s|)` or than three steps of their motion, a complex root and its
    /// conjugate included ([`Failure::Merging`]).
    fn continue_roots(&self, tracked: &[Track], tau: f64, h: f64, merging: f64) -> Result<Vec<Track>, Failure> {
        let delta = self.at(tau);
        let mut out = Vec::with_capacity(tracked.len());
        for (i, t) in tracked.iter().enumerate() {
            let predicted = fold(t.s + t.offset + t.velocity.unwrap_or_default() * h);
            let own = if is_real(t.s) { f64::INFINITY } else { 2.0 * t.s.im };
            let nearest = tracked
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, u)| (u.s - t.s).norm().min((u.s.conj() - t.s).norm()))
                .fold(own, f64::min);
            let r = delta.newton(predicted, t.v.as_ref());
            let s = fold(r.s);
            if !r.converged || (s - predicted).norm() > (nearest / 3.0).min(0.5 * (1.0 + t.s.norm())) {
                return Err(Failure::Step);
            }
            out.push(Track { s, velocity: Some((s - t.s) / h), offset: C64::new(0.0, 0.0), v: Some(r.v) });
        }
        let motion = |a: &Track| 3.0 * h * a.velocity.unwrap_or_default().norm();
        let close = |a: &Track, d: f64, extra: f64| d < (motion(a) + extra).max(merging * (1.0 + a.s.norm()));
        let merging = out.iter().enumerate().any(|(i, a)| {
            (!is_real(a.s) && close(a, 2.0 * a.s.im, motion(a)))
                || out[i + 1..].iter().any(|b| close(a, (a.s - b.s).norm().min((a.s.conj() - b.s).norm()), motion(b)))
        });
        if merging { Err(Failure::Merging) } else { Ok(out) }
    }

    /// Continues the root `s` (exact at the delay after `points`) backwards
    /// over `points`, raising each point it is right of; stops at a Newton
    /// failure or once the root is a window left of the abscissa. True when
    /// some point was raised.
    fn backfill(&self, points: &mut [SweepPoint], mut s: C64) -> bool {
        let mut raised = false;
        for p in points.iter_mut().rev() {
            let r = self.at(p.tau).newton(s, None);
            if !r.converged {
                break;
            }
            s = fold(r.s);
            if s.re > p.abscissa + 1e-10 * (1.0 + p.abscissa.abs()) {
                *p = SweepPoint { tau: p.tau, abscissa: s.re, rightmost: s };
                raised = true;
            } else if s.re < p.abscissa - self.options.window {
                break;
            }
        }
        raised
    }
}

/// Tracks closer than this (relative) are merging roots ([`Certification::Periodic`]).
pub(super) const MERGING: f64 = 1e-3;

/// Tracks closer than this (relative) found one root twice.
pub(super) const DUPLICATE: f64 = 1e-9;

/// The check's roots, each with the velocity and vector of the continued
/// root it coincides with (if any), so that prediction goes on across checks.
fn inherit_velocities(checked: Vec<Track>, continued: &[Track]) -> Vec<Track> {
    checked
        .into_iter()
        .map(|t| match continued.iter().find(|c| (c.s - t.s).norm() <= 1e-8 * (1.0 + t.s.norm())) {
            Some(c) => Track { velocity: c.velocity, v: c.v.clone(), ..t },
            None => t,
        })
        .collect()
}

/// True when `alpha` at `tau` is off the linear extrapolation of the last
/// two points by more than half the extrapolated change plus `1e-6 (1 + |alpha|)`.
fn jumped(points: &[SweepPoint], tau: f64, alpha: f64) -> bool {
    let [.., a, b] = points else { return false };
    let change = (b.abscissa - a.abscissa) / (b.tau - a.tau) * (tau - b.tau);
    (alpha - b.abscissa - change).abs() > 0.5 * change.abs() + 1e-6 * (1.0 + b.abscissa.abs())
}

#[cfg(test)]
mod tests {
    use nalgebra::DMatrix;

    use super::*;

    fn mode(k: f64, kd: f64, c: f64) -> DelayedSecondOrder {
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        DelayedSecondOrder { mass: one(1.0), damping: one(c), stiffness: one(k), delayed_stiffness: one(kd), tau: 0.0 }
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
    fn sweep_split_tells_two_close_roots_from_a_double_one() {
        let options = SweepOptions::default();
        // Two real roots 2e-3 apart, s^2 + 2 s + (1 - 1e-6) = 0 (an ODE), reported as one double root.
        let close = mode(1.0 - 1e-6, 0.0, 2.0);
        let split = Tracker::new(&close, &options).expect("system").split(C64::new(-1.0, 0.0), 2, 0.0).expect("split");
        let mut re: Vec<f64> = split.iter().map(|s| s.re).collect();
        re.sort_by(f64::total_cmp);
        assert!((re[0] + 1.001).abs() < 1e-12 && (re[1] + 0.999).abs() < 1e-12, "{split:?}");
        // A complex pair 2e-3 apart, s^2 + 2 s + (1 + 1e-6): one track for both.
        let pair = mode(1.0 + 1e-6, 0.0, 2.0);
        let split = Tracker::new(&pair, &options).expect("system").split(C64::new(-1.0, 0.0), 2, 0.0).expect("split");
        assert!(split.len() == 1 && (split[0] - C64::new(-1.0, 1e-3)).norm() < 1e-12, "{split:?}");
        // A genuine double root, s^2 + 2 s + 1: Newton stalls, no split.
        let double = mode(1.0, 0.0, 2.0);
        assert_eq!(Tracker::new(&double, &options).expect("system").split(C64::new(-1.0, 0.0), 2, 0.0), None);
    }
}
