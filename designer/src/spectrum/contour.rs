//! The roots inside a small circle from contour integrals of the exact
//! characteristic matrix: their number (the argument principle), their power
//! sums, and from those the roots themselves (Newton's identities).

use nalgebra::DMatrix;

use super::characteristic::CharacteristicMatrix;
use super::dde::{C64, Dde};
use super::refine;

/// What the contour integrals need of a characteristic matrix: its
/// logarithmic derivative `tr(Delta^-1 Delta')`, and Newton's method.
pub(crate) trait Analytic {
    /// `d/ds log det Delta(s)`, or `None` where `Delta(s)` is singular.
    fn log_derivative(&self, s: C64) -> Option<C64>;
    /// The last iterate of Newton's method from `s`.
    fn newton(&self, s: C64) -> C64;
}

/// The first-order matrix `s I - A0 - sum_k A_k e^{-s tau_k}` (the baseline engine).
impl Analytic for Dde {
    fn log_derivative(&self, s: C64) -> Option<C64> {
        refine::log_derivative(self, s)
    }

    fn newton(&self, s: C64) -> C64 {
        refine::newton(self, s).0
    }
}

impl Analytic for CharacteristicMatrix {
    fn log_derivative(&self, s: C64) -> Option<C64> {
        CharacteristicMatrix::log_derivative(self, s)
    }

    fn newton(&self, s: C64) -> C64 {
        CharacteristicMatrix::newton(self, s, None).s
    }
}

/// Most roots in one circle that are recovered one by one; a larger cluster
/// is reported at its mean.
pub(crate) const MAX_SPLIT: usize = 8;

/// A circle `|s - center| < radius` and the normalized power sums of the
/// characteristic roots inside it.
#[derive(Debug, Clone)]
pub(crate) struct Moments {
    /// The center c.
    pub center: C64,
    /// The radius r.
    pub radius: f64,
    /// `sums[k] = sum_i ((s_i - c) / r)^k` over the roots inside, with
    /// multiplicity, for `k = 0..=MAX_SPLIT`: `sums[0]` is the count (real).
    pub sums: [C64; MAX_SPLIT + 1],
    /// The same from the even nodes alone and from the odd nodes alone: two
    /// independent rules of half the size, whose disagreement shows the
    /// rounding noise of the integrand.
    pub halves: [[C64; MAX_SPLIT + 1]; 2],
}

impl Moments {
    /// The count, rounded (it was checked to be near an integer).
    pub fn count(&self) -> usize {
        self.sums[0].re.round().max(0.0) as usize
    }

    /// How far the count is from the nearest integer (rounding noise).
    pub fn deviation(&self) -> f64 {
        (self.sums[0] - self.sums[0].re.round()).norm()
    }

    /// The mean of the roots inside (the center when there are none).
    pub fn mean(&self) -> C64 {
        let count = self.sums[0].re;
        if count > 0.5 { self.center + self.sums[1] * (self.radius / count) } else { self.center }
    }
}

/// The moments `(1 / 2 pi i) \oint ((s - c) / r)^k Delta'/Delta ds` on the
/// circle, by the trapezoidal rule on `points` nodes (geometrically
/// convergent: with the nearest root outside at `R r` and every root inside
/// within `rho r`, the error of the k-th sum is about `R^(k - points) +
/// rho^(points + k)`). `None` if `Delta` is singular at a node or the count
/// is not near an integer (a root close to the circle).
pub(crate) fn moments(dde: &impl Analytic, center: C64, radius: f64, points: usize) -> Option<Moments> {
    let points = points + points % 2;
    let zero = [C64::new(0.0, 0.0); MAX_SPLIT + 1];
    let (mut sums, mut halves) = (zero, [zero, zero]);
    for j in 0..points {
        let z = C64::from_polar(1.0, 2.0 * std::f64::consts::PI * j as f64 / points as f64);
        // ds = i r z dphi, so the integral is the mean of r z Delta'/Delta.
        let mut g = dde.log_derivative(center + z * radius)? * z * radius / points as f64;
        for k in 0..=MAX_SPLIT {
            sums[k] += g;
            halves[j % 2][k] += 2.0 * g;
            g *= z;
        }
    }
    let count = sums[0];
    let near_integer = (count.re - count.re.round()).abs() < 0.05;
    (near_integer && count.im.abs() < 1e-6 * count.norm().max(1.0)).then_some(Moments { center, radius, sums, halves })
}

/// The `m` roots whose power sums are `sums[1..=m]`: Newton's identities give
/// the elementary symmetric functions `e_k`, and the roots are those of
/// `z^m - e_1 z^(m-1) + e_2 z^(m-2) - ...` (closed form for `m <= 2`, the
/// eigenvalues of the companion matrix otherwise). `None` for `m > MAX_SPLIT`
/// or if the eigenvalue iteration fails.
pub(crate) fn roots_from_sums(sums: &[C64], m: usize) -> Option<Vec<C64>> {
    if m == 0 || m > MAX_SPLIT || sums.len() <= m {
        return (m == 0).then(Vec::new);
    }
    let mut e = vec![C64::new(1.0, 0.0)];
    for k in 1..=m {
        let sum = (1..=k).fold(C64::new(0.0, 0.0), |acc, i| {
            let term = e[k - i] * sums[i];
            if i % 2 == 1 { acc + term } else { acc - term }
        });
        e.push(sum / k as f64);
    }
    match m {
        1 => Some(vec![e[1]]),
        2 => {
            let root = (e[1] * e[1] * 0.25 - e[2]).sqrt();
            Some(vec![e[1] * 0.5 + root, e[1] * 0.5 - root])
        }
        _ => {
            // Companion matrix of z^m + a_1 z^(m-1) + ... + a_m, a_k = (-1)^k e_k.
            let companion = DMatrix::from_fn(m, m, |i, j| match i {
                0 if j % 2 == 0 => e[j + 1],
                0 => -e[j + 1],
                _ if i == j + 1 => C64::new(1.0, 0.0),
                _ => C64::new(0.0, 0.0),
            });
            let schur = nalgebra::linalg::Schur::try_new(companion, f64::EPSILON, 1000)?;
            Some(schur.eigenvalues()?.iter().copied().collect())
        }
    }
}

/// The roots in the circle of `moments`, with multiplicities.
///
/// The roots recovered from the power sums are grouped: two lie in one
/// cluster when closer than the resolution of the sums, the larger of
/// `eps^(1/m)` (relative; a root of multiplicity m spreads that much under
/// rounding, and no method can tell it from m roots that close) and a
/// multiple of the disagreement of the two half rules (the actual noise).
/// A single root is refined by Newton's method on `Delta`; a cluster that is
/// the whole circle is a multiple root, reported at the mean (exact where
/// Newton stalls at `eps^(1/m)`); a smaller cluster is counted again in a
/// circle of its own.
pub(crate) fn resolve(dde: &impl Analytic, moments: &Moments, depth: usize) -> Vec<(C64, usize)> {
    let m = moments.count();
    let (c, r, mean) = (moments.center, moments.radius, moments.mean());
    if m <= 1 {
        return if m == 1 { vec![(dde.newton(mean), 1)] } else { Vec::new() };
    }
    let Some(zeta) = roots_from_sums(&moments.sums, m) else { return vec![(mean, m)] };
    // How far the roots of the half rules lie from those of the full rule.
    let noise = moments.halves.iter().fold(0.0_f64, |acc, half| match roots_from_sums(half, m) {
        Some(h) => zeta.iter().fold(acc, |a, z| a.max(h.iter().map(|y| (y - z).norm()).fold(f64::INFINITY, f64::min))),
        None => f64::INFINITY,
    });
    let floor = RESOLUTION * f64::EPSILON.powf(1.0 / m as f64) * (1.0 + c.norm()) / r;
    let tol = floor.max(NOISE_MARGIN * noise);
    let clusters = single_linkage(&zeta, tol);
    if clusters.len() == 1 {
        return vec![(mean, m)];
    }
    let at = |z: C64| c + z * r;
    let mut out = Vec::new();
    for cluster in &clusters {
        let others = || zeta.iter().enumerate().filter(|(i, _)| !cluster.contains(i)).map(|(_, z)| *z);
        let inside = cluster.iter().fold(C64::new(0.0, 0.0), |acc, &i| acc + zeta[i]) / cluster.len() as f64;
        let gap = others().map(|z| (z - inside).norm()).fold(f64::INFINITY, f64::min) * r;
        if cluster.len() == 1 {
            // Newton from the recovered root, unless it leaves for a neighbour.
            let (start, s) = (at(inside), dde.newton(at(inside)));
            out.push((if (s - start).norm() < 0.25 * gap { s } else { start }, 1));
            continue;
        }
        let k = cluster.len();
        let again = (depth < 3).then(|| moments_of(dde, at(inside), 0.4 * gap)).flatten().filter(|x| x.count() == k);
        match again {
            Some(x) => out.extend(resolve(dde, &x, depth + 1)),
            None => out.push((at(inside), k)),
        }
    }
    out
}

/// The moments on a circle of radius `r` around `center`, or where the count
/// fails or is not an integer to `1e-8` (a root close to the circle, or a
/// circle inside the rounding noise of a nearly multiple root, where Newton
/// can stop at several points), on wider ones, as long as they stay clear of
/// the roots already `listed` (the caller drops those found again).
pub(crate) fn count_around(dde: &impl Analytic, center: C64, r: f64, listed: &[C64]) -> Option<Moments> {
    let mut radius = r;
    let mut best: Option<Moments> = None;
    loop {
        if let Some(moments) = moments_of(dde, center, radius) {
            if moments.deviation() < 1e-8 {
                return Some(moments);
            }
            if best.as_ref().is_none_or(|b| moments.deviation() < b.deviation()) {
                best = Some(moments);
            }
        }
        radius *= 4.0;
        if radius > 0.05 * (1.0 + center.norm()) || listed.iter().any(|s| (s - center).norm() < 1.25 * radius) {
            return best;
        }
    }
}

/// The moments on the circle with the usual node count, or on half of it
/// with more nodes when a root lies close to the first.
pub(crate) fn moments_of(dde: &impl Analytic, center: C64, radius: f64) -> Option<Moments> {
    moments(dde, center, radius, POINTS).or_else(|| moments(dde, center, 0.5 * radius, 2 * POINTS))
}

/// Trapezoid nodes on a circle: with every other root at least 2.5 radii
/// from the center (see the callers), each half rule is accurate to about
/// `2.5^-(POINTS/2 - MAX_SPLIT)`, below rounding.
const POINTS: usize = 128;

/// Recovered roots closer than `RESOLUTION eps^(1/m)` relative are one root.
const RESOLUTION: f64 = 10.0;

/// ... or closer than this many times the disagreement of the half rules.
const NOISE_MARGIN: f64 = 30.0;

/// Clusters of points joined by steps shorter than `tol`.
fn single_linkage(points: &[C64], tol: f64) -> Vec<Vec<usize>> {
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    for i in 0..points.len() {
        let joined: Vec<usize> = (0..clusters.len())
            .filter(|&c| clusters[c].iter().any(|&j| (points[i] - points[j]).norm() < tol))
            .collect();
        let mut merged = vec![i];
        for &c in joined.iter().rev() {
            merged.extend(clusters.remove(c));
        }
        clusters.push(merged);
    }
    clusters
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_identities_recover_the_roots() {
        let want =
            [C64::new(0.3, 0.0), C64::new(-0.2, 0.1), C64::new(0.0, 0.5), C64::new(-0.4, -0.3), C64::new(0.1, 0.1)];
        for m in 1..=want.len() {
            let sums: Vec<C64> = (0..=m).map(|k| want[..m].iter().map(|z| z.powu(k as u32)).sum()).collect();
            let got = roots_from_sums(&sums, m).expect("roots");
            for w in &want[..m] {
                let nearest = got.iter().map(|g| (g - w).norm()).fold(f64::INFINITY, f64::min);
                assert!(nearest < 1e-13, "m {m}: {w} not in {got:?}");
            }
        }
    }

    #[test]
    fn a_double_root_and_a_simple_neighbour_are_told_apart() {
        // Eigenvalues -1 (twice) and -1 + 1e-3, all in one circle of radius 1e-2.
        let a0 = DMatrix::from_diagonal(&nalgebra::dvector![-1.0, -1.0, -1.0 + 1e-3]);
        let dde = Dde { a0, delayed: vec![] };
        let x = moments_of(&dde, C64::new(-1.0, 0.0), 1e-2).expect("moments");
        let mut got = resolve(&dde, &x, 0);
        got.sort_by_key(|a| a.1);
        assert_eq!(got.len(), 2, "{got:?}");
        assert!(got[0].1 == 1 && (got[0].0 - C64::new(-1.0 + 1e-3, 0.0)).norm() < 1e-14, "{got:?}");
        assert!(got[1].1 == 2 && (got[1].0 + 1.0).norm() < 1e-12, "{got:?}");
    }
}
