//! The spectrum engine against the exact values of
//! `shared/reference/delay-systems-methods-and-oracles.md` (O1, O5a, O7, O8,
//! O10), and on distinct roots closer than its grouping radius: two real
//! roots 1e-4 to 1e-6 apart, and the cusp of the paper's Fig. 6, where a
//! complex pair becomes two real roots (checked against Newton on the closed
//! form of `det Delta`).

#[path = "common/paper_dip.rs"]
mod paper_dip;

use designer::closed_loop::DelayedSecondOrder;
use designer::spectrum::{C64, Dde, Spectrum, SpectrumOptions, rightmost, roots_right_of};
use nalgebra::{DMatrix, dmatrix};

fn scalar(a: f64, b: f64, tau: f64) -> Dde {
    Dde { a0: DMatrix::from_element(1, 1, a), delayed: vec![(tau, DMatrix::from_element(1, 1, b))] }
}

fn find(spectrum: &Spectrum, want: C64) -> (C64, usize) {
    let r = spectrum
        .roots
        .iter()
        .min_by(|x, y| (x.s - want).norm().total_cmp(&(y.s - want).norm()))
        .unwrap_or_else(|| panic!("no roots at all, wanted {want}"));
    (r.s, r.multiplicity)
}

fn assert_root(spectrum: &Spectrum, want: C64, tol: f64) {
    let (got, _) = find(spectrum, want);
    println!("root {want:.13} computed {got:.13}");
    assert!((got - want).norm() <= tol * (1.0 + want.norm()), "wanted {want}, nearest {got}");
}

#[test]
fn o1_lambert_w_roots_of_scalar_dde() {
    // (a, b, tau, W0 root, W1 root)
    let cases = [
        (0.0, -1.0, 1.0, (-0.3181315052047641, 1.337235701430689), (-2.062277729598284, 7.588631178472513)),
        (
            0.0,
            -1.0,
            std::f64::consts::PI,
            (0.159403834901978, 0.584717885864480),
            (-0.2890711546580765, 2.46280867757334),
        ),
        (-1.0, -2.0, 1.0, (-0.0924843222914664, 1.997282691039464), (-1.363019832881977, 7.807518913600586)),
        (1.0, -2.0, 0.5, (-0.3258184862120253, 1.944957845411886), (-4.146935582757174, 15.04887678465118)),
        (0.5, -1.0, 1.0, (-0.1629092431060126, 0.972478922705943), (-2.073467791378587, 7.524438392325591)),
    ];
    for (a, b, tau, w0, w1) in cases {
        let dde = scalar(a, b, tau);
        let s = roots_right_of(&dde, w1.0 - 0.01, &SpectrumOptions::default()).unwrap();
        assert!(s.resolved);
        assert_root(&s, C64::new(w0.0, w0.1), 1e-12);
        assert_root(&s, C64::new(w0.0, -w0.1), 1e-12);
        assert_root(&s, C64::new(w1.0, w1.1), 1e-12);
        assert!((s.abscissa() - w0.0).abs() < 1e-12, "W0 is rightmost");
        // Exactly the W0 pair and the W1 pair lie right of the line.
        assert_eq!(s.count_right_of(w1.0 - 0.01), 4, "{:?}", s.roots);
    }
    // Two real roots (W0 and W-1) for a = 0, b = -0.2, tau = 1.
    let s = rightmost(&scalar(0.0, -0.2, 1.0), 3.0, &SpectrumOptions::default()).unwrap();
    assert_root(&s, C64::new(-0.259171101819074, 0.0), 1e-12);
    assert_root(&s, C64::new(-2.542641357773526, 0.0), 1e-12);
}

#[test]
fn o1_hopf_root_on_the_axis() {
    let s = rightmost(&scalar(0.0, -std::f64::consts::FRAC_PI_2, 1.0), 0.1, &SpectrumOptions::default()).unwrap();
    assert_root(&s, C64::new(0.0, std::f64::consts::FRAC_PI_2), 1e-13);
}

#[test]
fn o5a_triple_root_of_the_optimal_pdp_mode() {
    // q'' + alpha q - beta q(t - tau) = 0 with alpha = 1/tau^2, beta = 2/(e tau^2):
    // a triple root at -1/tau; next roots (-4.8386020477829 +- 8.3668155066743i)/tau.
    for tau in [0.1, 1.0, 2.5] {
        let alpha = 1.0 / (tau * tau);
        let beta = 2.0 / (std::f64::consts::E * tau * tau);
        let dde = Dde { a0: dmatrix![0.0, 1.0; -alpha, 0.0], delayed: vec![(tau, dmatrix![0.0, 0.0; beta, 0.0])] };
        let s = rightmost(&dde, 4.0 / tau, &SpectrumOptions::default()).unwrap();
        let (triple, multiplicity) = find(&s, C64::new(-1.0 / tau, 0.0));
        println!("tau {tau}: triple root {triple:.15} (multiplicity {multiplicity}), published {}", -1.0 / tau);
        assert_eq!(multiplicity, 3);
        assert!((triple * tau + 1.0).norm() < 1e-10, "{triple}");
        assert_root(&s, C64::new(-4.8386020477829, 8.3668155066743) / tau, 1e-11);
        assert!((s.abscissa() * tau + 1.0).abs() < 1e-10);
    }
}

#[test]
fn o5a_two_identical_modes_give_a_six_fold_root() {
    // Two uncoupled copies of the O5a mode: a root of multiplicity 6 at -1/tau.
    for tau in [0.1, 1.0] {
        let (alpha, beta) = (1.0 / (tau * tau), 2.0 / (std::f64::consts::E * tau * tau));
        let mut a0 = DMatrix::zeros(4, 4);
        let mut a1 = DMatrix::zeros(4, 4);
        for k in [0, 2] {
            (a0[(k, k + 1)], a0[(k + 1, k)], a1[(k + 1, k)]) = (1.0, -alpha, beta);
        }
        let s = rightmost(&Dde { a0, delayed: vec![(tau, a1)] }, 1.0 / tau, &SpectrumOptions::default()).unwrap();
        let (root, multiplicity) = find(&s, C64::new(-1.0 / tau, 0.0));
        println!("tau {tau}: {root:.15} (multiplicity {multiplicity}), exact {}; {:?}", -1.0 / tau, s.roots);
        assert_eq!(multiplicity, 6);
        assert!((root * tau + 1.0).norm() < 1e-9, "{root}");
        assert_eq!(s.roots.len(), 1);
    }
}

#[test]
fn o8_no_spurious_roots_for_a_long_delay() {
    // x' = -x + y(t - tau), y' = -y: the only root is -1 (double).
    for tau in [20.0, 50.0] {
        let dde = Dde { a0: dmatrix![-1.0, 0.0; 0.0, -1.0], delayed: vec![(tau, dmatrix![0.0, 1.0; 0.0, 0.0])] };
        // Right of -1.5 the disc bound grows like e^{1.5 tau}: the size limit is
        // reached, where plain collocation shows spurious pairs right of -1.
        let options = SpectrumOptions { max_matrix_size: 402, ..SpectrumOptions::default() };
        let s = rightmost(&dde, 0.5, &options).unwrap();
        println!("tau {tau}: {:?}", s.roots);
        assert_eq!(s.roots.len(), 1, "{:?}", s.roots);
        assert_eq!(s.roots[0].multiplicity, 2);
        assert!((s.roots[0].s + 1.0).norm() < 1e-10);
        let s = roots_right_of(&dde, -0.9, &options).unwrap();
        assert!(s.roots.is_empty(), "spurious roots reported: {:?}", s.roots);
    }
}

#[test]
fn o7_neuron_demo_with_two_delays() {
    // x' = -k x + beta x(t - tau_s) + [[0, a12],[0, 0]] x(t - tau2) + [[0, 0],[a21, 0]] x(t - tau1)
    let neuron = |a21: f64| Dde {
        a0: dmatrix![-0.5, 0.0; 0.0, -0.5],
        delayed: vec![(1.5, dmatrix![-1.0, 0.0; 0.0, -1.0]), (0.2, dmatrix![0.0, 1.0; a21, 0.0])],
    };
    let s = rightmost(&neuron(2.34), 1.0, &SpectrumOptions::default()).unwrap();
    for want in [C64::new(0.3088659978, 0.0), C64::new(-0.0971279524, 0.0), C64::new(-0.4558476549, 1.6884551234)] {
        assert_root(&s, want, 1e-9);
    }
    let s = rightmost(&neuron(0.5), 0.1, &SpectrumOptions::default()).unwrap();
    assert_root(&s, C64::new(-0.0332771061, 0.8977591587), 1e-9);
    let s = rightmost(&neuron(0.807123224967979), 0.1, &SpectrumOptions::default()).unwrap();
    assert_root(&s, C64::new(0.0, 0.781965162120929), 1e-11);
}

#[test]
fn o10_tds_control_example_needs_adaptive_size() {
    let dde = Dde {
        a0: dmatrix![-1.0, 0.0, 0.0, 0.0; 0.0, 1.0, 0.0, 0.0; 0.0, 0.0, -10.0, -4.0; 0.0, 0.0, 4.0, -10.0],
        delayed: vec![(
            1.0,
            dmatrix![3.0, 3.0, 3.0, 3.0; 0.0, -1.5, 0.0, 0.0; 0.0, 0.0, 3.0, -5.0; 0.0, 5.0, 5.0, 5.0],
        )],
    };
    let s = roots_right_of(&dde, -0.5, &SpectrumOptions::default()).unwrap();
    for want in [
        C64::new(0.617642467, 0.0),
        C64::new(0.272774828, 0.880380971),
        C64::new(-0.452716816, 6.881164585),
        C64::new(-0.453030981, 1.179697848),
        C64::new(-0.479923660, 4.819875556),
    ] {
        assert_root(&s, want, 1e-8);
    }
    assert!((s.abscissa() - 0.617642467).abs() < 1e-8);
    // The far root -2.4203 + 74.82i is right of -2.5: the size must adapt to reach it.
    let s = roots_right_of(&dde, -2.5, &SpectrumOptions::default()).unwrap();
    println!("N = {}, size {}", s.nodes, s.matrix_size);
    let (far, _) = find(&s, C64::new(-2.4203, 74.82));
    assert!((far - C64::new(-2.4203, 74.82)).norm() < 1e-2, "{far}");
}

/// A scalar analytic function with its first two derivatives.
type Jet = dyn Fn(C64) -> [C64; 3];

/// The two roots of `f` near a (nearly) double root by Newton on `f` alone,
/// independent of the engine: the critical point `f'(c) = 0` near `guess`,
/// then Newton on `f` from `c + sqrt(-2 f(c) / f''(c))` and on `f / (s - s1)`
/// (deflated, so that it cannot return to `s1`) from `c - sqrt(..)`.
/// Returns `c` too (the mean of the pair to `O(gap^2)`, and well conditioned
/// where the pair itself is not), and the quadratic model's gap `2 |sqrt(..)|`.
fn pair_near(f: &Jet, guess: C64) -> (C64, f64, [C64; 2]) {
    let newton = |mut s: C64, step: &dyn Fn(C64) -> C64| {
        for _ in 0..100 {
            let ds = step(s);
            s -= ds;
            if ds.norm() < 1e-16 * (1.0 + s.norm()) {
                break;
            }
        }
        s
    };
    let c = newton(guess, &|s| f(s)[1] / f(s)[2]);
    let [v, _, d2] = f(c);
    // (Not from c itself, where f' = 0.)
    let half = (-2.0 * v / d2).sqrt();
    let half = if half.norm() < 1e-9 { C64::new(1e-9, 0.0) } else { half };
    let first = newton(c + half, &|s| f(s)[0] / f(s)[1]);
    let second = newton(c - half, &|s| f(s)[0] / (f(s)[1] - f(s)[0] / (s - first)));
    (c, 2.0 * half.norm(), [first, second])
}

/// `det(s^2 I + K + K_d e^{-s tau})` of a 2x2 second-order loop, with two derivatives.
fn second_order_det(k: [[f64; 2]; 2], kd: [[f64; 2]; 2], tau: f64) -> impl Fn(C64) -> [C64; 3] {
    move |s: C64| {
        let e = (-s * tau).exp();
        let id = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
        let a = |i: usize, j: usize| {
            [
                s * s * id(i, j) + k[i][j] + kd[i][j] * e,
                2.0 * s * id(i, j) - tau * kd[i][j] * e,
                C64::from(2.0 * id(i, j)) + tau * tau * kd[i][j] * e,
            ]
        };
        let (p, q, r, t) = (a(0, 0), a(1, 1), a(0, 1), a(1, 0));
        [
            p[0] * q[0] - r[0] * t[0],
            p[1] * q[0] + p[0] * q[1] - r[1] * t[0] - r[0] * t[1],
            p[2] * q[0] + 2.0 * p[1] * q[1] + p[0] * q[2] - r[2] * t[0] - 2.0 * r[1] * t[1] - r[0] * t[2],
        ]
    }
}

fn report(spectrum: &Spectrum, want: &[C64], tol: f64) {
    for &w in want {
        let (got, multiplicity) = find(spectrum, w);
        println!(
            "  expected {w:.14}  computed {got:.14}  (multiplicity {multiplicity}, error {:.1e})",
            (got - w).norm()
        );
        assert_eq!(multiplicity, 1, "a simple root reported as multiple: {:?}", spectrum.roots);
        assert!((got - w).norm() <= tol, "wanted {w}, nearest {got}: {:?}", spectrum.roots);
    }
}

#[test]
fn two_distinct_real_roots_close_together() {
    let opts = SpectrumOptions::default();
    for gap in [1e-4, 1e-5, 1e-6] {
        // Normal and non-normal ODEs with eigenvalues -1 and -1 + gap.
        for a0 in [dmatrix![-1.0, 0.0; 0.0, -1.0 + gap], dmatrix![-1.0, 1.0; 0.0, -1.0 + gap]] {
            let s = rightmost(&Dde { a0: a0.clone(), delayed: vec![] }, 0.5, &opts).unwrap();
            println!("ODE, gap {gap:e}, A0 = {a0:?}");
            report(&s, &[C64::new(-1.0 + gap, 0.0), C64::new(-1.0, 0.0)], 1e-10);
            assert_eq!(s.roots.len(), 2, "{:?}", s.roots);
        }
    }
    // Delayed: x1' = -x1 + x2, x2' = (-1 + gap) x2 + eps x1(t - 1), with
    // det Delta = (s + 1)(s + 1 - gap) - eps e^{-s}: two real roots about
    // 6.8e-5 apart (eps < 0 pulls them together), the rest far to the left.
    let (gap, eps) = (1e-4, -5e-10);
    let dde = Dde { a0: dmatrix![-1.0, 1.0; 0.0, -1.0 + gap], delayed: vec![(1.0, dmatrix![0.0, 0.0; eps, 0.0])] };
    let f = move |s: C64| {
        let e = (-s).exp();
        [(s + 1.0) * (s + 1.0 - gap) - eps * e, 2.0 * s + 2.0 - gap + eps * e, C64::from(2.0) - eps * e]
    };
    let (_, _, want) = pair_near(&f, C64::new(-1.0, 0.0));
    assert!(want.iter().all(|w| w.im == 0.0) && (want[0] - want[1]).norm() > 5e-5, "{want:?}");
    let s = rightmost(&dde, 0.5, &opts).unwrap();
    println!("delayed, roots {} apart", (want[0] - want[1]).norm());
    report(&s, &want, 1e-10);
    assert_eq!(s.roots.len(), 2, "{:?}", s.roots);
}

/// The paper's Fig. 6 (the under-actuated double inverted pendulum): near
/// tau = 0.14022 the rightmost complex pair meets the real axis and splits
/// into two real roots. The engine's abscissa and roots are checked against
/// Newton on the closed form of `det Delta`, on a grid over the cusp and at
/// `tau* +- 10^-k`, where the two real roots are as close as `1e-6`.
#[test]
fn fig6_cusp_where_a_complex_pair_becomes_two_real_roots() {
    let DelayedSecondOrder { stiffness, delayed_stiffness, .. } = paper_dip::closed_loop(0.0);
    let arr = |m: &DMatrix<f64>| [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]];
    let det = |tau: f64| second_order_det(arr(&stiffness), arr(&delayed_stiffness), tau);
    // The cusp: f = f' = 0 in (sigma, tau), by Newton (d/dtau by differences).
    let (mut sigma, mut tau_c) = (-2.56, 0.140225);
    for _ in 0..30 {
        let [v, d1, d2] = det(tau_c)(C64::from(sigma));
        let h = 1e-7;
        let [vp, d1p, _] = det(tau_c + h)(C64::from(sigma));
        let [vm, d1m, _] = det(tau_c - h)(C64::from(sigma));
        let (vt, d1t) = ((vp.re - vm.re) / (2.0 * h), (d1p.re - d1m.re) / (2.0 * h));
        // [[d1, vt], [d2, d1t]] (dsigma, dtau) = -(v, d1)
        let j = d1.re * d1t - vt * d2.re;
        sigma -= (v.re * d1t - vt * d1.re) / j;
        tau_c -= (d1.re * d1.re - d2.re * v.re) / j;
    }
    println!("cusp: double root {sigma:.15} at tau* = {tau_c:.17}");
    let opts = SpectrumOptions::default();
    let grid = (0..=40).map(|i| 0.1400 + 0.0004 * i as f64 / 40.0);
    let near = (5..=15).flat_map(|k| [tau_c - 10f64.powi(-k), tau_c + 10f64.powi(-k)]);
    // At tau* itself and its neighbours in floating point the pair cannot be
    // resolved better than about 1e-7 (rounding of tau alone moves it that much).
    let ulp = tau_c * f64::EPSILON;
    let near = near.chain((-3..=3).map(|j| tau_c + j as f64 * ulp));
    let (mut worst, mut unresolved, mut closest) = (0.0_f64, 0.0_f64, f64::INFINITY);
    for tau in grid.chain(near) {
        let lp = DelayedSecondOrder {
            mass: DMatrix::identity(2, 2),
            damping: DMatrix::zeros(2, 2),
            stiffness: stiffness.clone(),
            delayed_stiffness: delayed_stiffness.clone(),
            tau,
        };
        let s = rightmost(&lp.to_dde().unwrap(), 1.0, &opts).unwrap();
        // The pair around the critical point of f nearest the cusp's
        // abscissa; far right of the cusp the lower root may have left (and
        // met another real root): then only the upper one is checked.
        let newton_step = |w: C64| (det(tau)(w)[0] / det(tau)(w)[1]).norm();
        let (mid, gap, pair) = pair_near(&det(tau), C64::from(sigma));
        let pair: Vec<C64> = pair.into_iter().filter(|w| newton_step(*w) < 1e-6).collect();
        assert!(!pair.is_empty(), "no root near the cusp");
        let want = pair.iter().map(|w| w.re).fold(f64::NEG_INFINITY, f64::max);
        let error = (s.abscissa() - want).abs();
        println!(
            "tau {tau:.17}: abscissa {:.13} expected {want:.13} (error {error:.1e}), pair {gap:.1e} apart, multiplicities {:?}",
            s.abscissa(),
            s.roots.iter().map(|r| r.multiplicity).collect::<Vec<_>>()
        );
        if gap > 1e-6 {
            // Both computations see the pair through the rounding errors of
            // det Delta: each root moves by up to eps sum|terms| / |f'| = 3e-13 / gap.
            let tol = 1e-9_f64.max(3e-13 / gap);
            assert!(error < tol, "tau {tau}: abscissa {} expected {want}", s.abscissa());
            // Both roots, if the second is in the window of `rightmost`.
            for w in pair.into_iter().filter(|w| w.re > want - 0.9) {
                let (got, _) = find(&s, w);
                assert!((got - w).norm() < tol, "tau {tau}: root {w} computed as {got}");
            }
            assert!(s.roots.iter().all(|r| r.multiplicity == 1), "tau {tau}: {:?}", s.roots);
            worst = worst.max(error);
            closest = closest.min(gap);
        } else {
            // Closer than about 1e-6 neither computation resolves the pair
            // (one ulp of tau moves it by 3e-7): two roots or one double root
            // near the critical point, with the right mean.
            let near: Vec<_> = s.roots.iter().filter(|r| (r.s - mid).norm() < 1e-5).collect();
            let count: usize = near.iter().map(|r| r.multiplicity).sum();
            let mean = near.iter().map(|r| r.s * r.multiplicity as f64).sum::<C64>() / count as f64;
            println!("  unresolved: mean {mean:.13} expected {mid:.13} (error {:.1e})", (mean - mid).norm());
            assert_eq!(count, 2, "tau {tau}: {:?}", s.roots);
            let tol = if near.len() == 1 { 1e-9 } else { 1e-6 };
            assert!((mean - mid).norm() < tol && error < 1e-6, "tau {tau}: {:?}", s.roots);
            unresolved = unresolved.max(error);
        }
    }
    println!(
        "largest abscissa error {worst:.1e} (pairs resolved, down to {closest:.1e} apart), {unresolved:.1e} (pairs unresolved)"
    );
}
