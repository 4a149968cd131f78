//! Adaptive Gauss-Kronrod (7-15) quadrature of vector-valued integrands, on
//! an interval and on the half-line `[0, ∞)` split into octaves.

use nalgebra::DVector;

/// The 15 Kronrod abscissae on `[-1, 1]` are `±KRONROD_X[i]`; the 7 Gauss
/// abscissae are the odd-indexed ones.
const KRONROD_X: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const KRONROD_W: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Weights of the Gauss nodes `KRONROD_X[1], [3], [5], [7]`.
const GAUSS_W: [f64; 4] =
    [0.129_484_966_168_869_7, 0.279_705_391_489_276_7, 0.381_830_050_505_118_9, 0.417_959_183_673_469_4];

/// Deepest bisection of one octave (a safeguard; smooth integrands stop
/// long before).
const MAX_DEPTH: u32 = 40;

/// The Kronrod estimate of `∫_a^b f` and its error bound, the largest
/// component of `|K15 - G7|`.
fn kronrod(f: &impl Fn(f64) -> DVector<f64>, a: f64, b: f64) -> (DVector<f64>, f64) {
    let (mid, half) = ((a + b) / 2.0, (b - a) / 2.0);
    let centre = f(mid);
    let mut k15 = &centre * KRONROD_W[7];
    let mut g7 = &centre * GAUSS_W[3];
    for i in 0..7 {
        let pair = f(mid - half * KRONROD_X[i]) + f(mid + half * KRONROD_X[i]);
        k15 += &pair * KRONROD_W[i];
        if i % 2 == 1 {
            g7 += &pair * GAUSS_W[i / 2];
        }
    }
    let error = (&k15 - &g7).amax() * half;
    (k15 * half, error)
}

/// `∫_a^b f` to within `abs_tol` (summed over the pieces), by bisecting
/// every piece whose Kronrod error exceeds its share of the tolerance.
pub fn integrate(f: &impl Fn(f64) -> DVector<f64>, a: f64, b: f64, abs_tol: f64) -> DVector<f64> {
    let mut pending = vec![(a, b, 0u32)];
    let mut total: Option<DVector<f64>> = None;
    while let Some((lo, hi, depth)) = pending.pop() {
        let (value, error) = kronrod(f, lo, hi);
        let share = abs_tol * (hi - lo) / (b - a);
        if error <= share || depth >= MAX_DEPTH {
            total = Some(total.map_or_else(|| value.clone(), |t| t + &value));
        } else {
            let mid = (lo + hi) / 2.0;
            pending.push((lo, mid, depth + 1));
            pending.push((mid, hi, depth + 1));
        }
    }
    total.expect("at least one piece")
}

/// `∫_0^cutoff f` for an integrand whose features sit near `scale` and
/// which decays beyond it: the pieces are `[0, scale / 2^10]` and then
/// octaves up to `cutoff`. A first pass of one Kronrod rule per piece sizes
/// the integral; the second integrates each piece adaptively to
/// `rel_tol` of that size.
pub fn half_line(f: &impl Fn(f64) -> DVector<f64>, scale: f64, cutoff: f64, rel_tol: f64) -> DVector<f64> {
    let mut edges = vec![0.0, scale / 1024.0];
    while *edges.last().expect("non-empty") < cutoff {
        let next = 2.0 * edges.last().expect("non-empty");
        edges.push(next.min(cutoff));
    }
    let coarse = edges.windows(2).map(|w| kronrod(f, w[0], w[1]).0.amax()).fold(0.0, f64::max);
    let abs_tol = rel_tol * coarse / (edges.len() - 1) as f64;
    let mut total = DVector::zeros(f(scale).len());
    for w in edges.windows(2) {
        total += integrate(f, w[0], w[1], abs_tol);
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_integrates_polynomials_of_degree_22_exactly() {
        // K15 is exact to degree 22: ∫_0^2 x^22 dx = 2^23 / 23.
        let (v, _) = kronrod(&|x| DVector::from_element(1, x.powi(22)), 0.0, 2.0);
        assert!((v[0] / (2f64.powi(23) / 23.0) - 1.0).abs() < 1e-13, "{}", v[0]);
    }

    #[test]
    fn a_lorentzian_peak_on_the_half_line() {
        // ∫_0^∞ g / ((x - 10)^2 + g^2) dx = π/2 + atan(10 / g), sharp for g = 0.01.
        let g = 0.01;
        let f = |x: f64| DVector::from_vec(vec![g / ((x - 10.0).powi(2) + g * g), 1.0 / (1.0 + x * x)]);
        let v = half_line(&f, 10.0, 1e9, 1e-10);
        let exact = std::f64::consts::FRAC_PI_2 + (10.0 / g).atan();
        assert!((v[0] - exact).abs() < 1e-8, "{} vs {exact}", v[0]);
        assert!((v[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-8, "{}", v[1]);
    }
}
