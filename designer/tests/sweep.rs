//! The tau-sweep of the rightmost root (Liu & Hu 2008, §4.2, Fig. 6) on the
//! paper's double inverted pendulum, checked point by point against the
//! exact spectrum engine.

use std::time::Instant;

use designer::closed_loop::DelayedSecondOrder;
use designer::spectrum::{C64, rightmost};
use designer::sweep::{Certification, Sweep, SweepError, SweepOptions, best_tau, tau_sweep};
use nalgebra::DMatrix;

#[path = "common/paper_dip.rs"]
mod paper_dip;

/// The paper's DIP loop (delay given per call).
fn dip() -> DelayedSecondOrder {
    paper_dip::closed_loop(0.0)
}

/// `q'' + 4 q - q(t - tau) = 0`: a PDP mode whose stability switches back and forth.
fn switching_mode() -> DelayedSecondOrder {
    let one = |v: f64| DMatrix::from_element(1, 1, v);
    DelayedSecondOrder {
        mass: one(1.0),
        damping: one(0.0),
        stiffness: one(4.0),
        delayed_stiffness: one(-1.0),
        tau: 0.0,
    }
}

/// The direct computation: `rightmost()` at this delay.
fn direct_abscissa(system: &DelayedSecondOrder, tau: f64, options: &SweepOptions) -> f64 {
    let at = DelayedSecondOrder { tau, ..system.clone() };
    rightmost(&at, options.window, &options.spectrum).expect("spectrum").abscissa()
}

fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect()
}

/// Delays where the abscissa changes sign (linear interpolation), after the first point.
fn crossings(sweep: &Sweep) -> Vec<f64> {
    sweep
        .points
        .windows(2)
        .skip(1)
        .filter(|w| (w[0].abscissa < 0.0) != (w[1].abscissa < 0.0))
        .map(|w| w[0].tau - w[0].abscissa * (w[1].tau - w[0].tau) / (w[1].abscissa - w[0].abscissa))
        .collect()
}

fn dip_sweep() -> Sweep {
    let start = Instant::now();
    let sweep = tau_sweep(&dip(), &grid(0.0, 0.3, 301), &SweepOptions::default()).expect("sweep");
    println!(
        "301-point sweep on [0, 0.3]: {:.1} ms, {} global checks, {} corrections",
        start.elapsed().as_secs_f64() * 1e3,
        sweep.global_checks,
        sweep.corrections
    );
    sweep
}

#[test]
fn fig6_rightmost_real_part_of_the_dip() {
    let sweep = dip_sweep();
    let p = &sweep.points;
    let min = p.iter().min_by(|a, b| a.abscissa.total_cmp(&b.abscissa)).expect("points");
    let cross = crossings(&sweep);
    println!("alpha(0) = {:.3e} (Fig. 6: 0)", p[0].abscissa);
    println!(
        "minimum alpha = {:.6} at tau = {:.3} (Fig. 6: near 0.14), root {:.6}",
        min.abscissa, min.tau, min.rightmost
    );
    println!("zero crossings: {cross:?} (Fig. 6: one, before 0.3)");
    for q in p.iter().step_by(20) {
        println!("  tau = {:.3}  alpha = {:+.6}  s = {:.5}", q.tau, q.abscissa, q.rightmost);
    }
    assert!(p[0].abscissa.abs() < 1e-9, "all roots on the axis at tau = 0");
    assert!((0.1..=0.2).contains(&min.tau), "minimum at {}", min.tau);
    assert!(min.abscissa < 0.0);
    assert_eq!(cross.len(), 1, "one zero crossing in (0, 0.3]");
    assert!(cross[0] > min.tau && cross[0] < 0.3);
    assert!(p.iter().filter(|q| q.tau > 0.0 && q.tau < cross[0]).all(|q| q.abscissa < 0.0));
    assert!(p.iter().all(|q| q.rightmost.im >= 0.0 && q.rightmost.re == q.abscissa));
}

#[test]
fn sweep_agrees_with_rightmost_at_every_grid_point() {
    let sweep = dip_sweep();
    let system = dip();
    let options = SweepOptions::default();
    let start = Instant::now();
    let mut worst = (0.0_f64, 0.0);
    for p in &sweep.points {
        let exact = direct_abscissa(&system, p.tau, &options);
        let diff = (p.abscissa - exact).abs();
        if diff >= worst.0 {
            worst = (diff, p.tau);
        }
        assert!(diff <= 1e-8, "tau = {}: sweep {} vs rightmost {}", p.tau, p.abscissa, exact);
    }
    println!(
        "301 direct rightmost() calls: {:.1} ms; largest disagreement {:.2e} at tau = {:.3}",
        start.elapsed().as_secs_f64() * 1e3,
        worst.0,
        worst.1
    );
}

#[test]
fn best_tau_on_the_first_stable_interval() {
    let sweep = dip_sweep();
    let end = crossings(&sweep)[0];
    let (tau, alpha) = best_tau(&dip(), 0.0, end, &SweepOptions::default()).expect("best tau");
    println!("best tau on (0, {end:.6}): {tau:.9} s, alpha = {alpha:.9} (paper: tau = 0.14 s)");
    assert!((0.1..=0.2).contains(&tau));
    let grid_min = sweep.points.iter().map(|p| p.abscissa).fold(f64::INFINITY, f64::min);
    println!("best grid value {grid_min:.9}");
    assert!(sweep.points.iter().all(|p| alpha <= p.abscissa + 1e-12));
}

#[test]
fn stability_switches_back_and_forth() {
    // q'' + 4 q - q(t - tau) = 0 (PDP mode w0^2 + kp = 3, kdp = 1): crossings
    // at s = ±i sqrt(5) for tau = (2l + 1) pi / sqrt(5) (destabilizing) and at
    // s = ±i sqrt(3) for tau = 2 l pi / sqrt(3) (stabilizing): stable on
    // (0, 1.405), unstable to 3.628, stable again to 4.215, then unstable.
    let mode = switching_mode();
    // A narrower window than the default: at tau ~ 4 the root chains crowd
    // the strip Re > alpha - 1 and rightmost() slows to about a second.
    let options = SweepOptions { window: 0.25, ..SweepOptions::default() };
    let sweep = tau_sweep(&mode, &grid(0.0, 4.5, 451), &options).expect("sweep");
    let (r5, r3, pi) = (5f64.sqrt(), 3f64.sqrt(), std::f64::consts::PI);
    let want = [pi / r5, 2.0 * pi / r3, 3.0 * pi / r5];
    let got = crossings(&sweep);
    println!("crossings {got:?}, exact {want:?}; {} checks, {} corrections", sweep.global_checks, sweep.corrections);
    assert_eq!(got.len(), 3);
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-3, "crossing {g} vs {w}");
    }
    for p in &sweep.points {
        let exact = direct_abscissa(&mode, p.tau, &options);
        assert!((p.abscissa - exact).abs() <= 1e-8, "tau = {}: {} vs {}", p.tau, p.abscissa, exact);
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let options = SweepOptions::default();
    assert_eq!(tau_sweep(&dip(), &[], &options), Err(SweepError::BadGrid));
    assert_eq!(tau_sweep(&dip(), &[0.1, 0.1], &options), Err(SweepError::BadGrid));
    assert_eq!(tau_sweep(&dip(), &[-0.1, 0.1], &options), Err(SweepError::BadGrid));
    let never = SweepOptions { certification: Certification::Periodic(0), ..options };
    assert_eq!(tau_sweep(&dip(), &[0.1], &never), Err(SweepError::BadOptions));
    assert_eq!(tau_sweep(&dip(), &[0.1], &SweepOptions { window: f64::NAN, ..options }), Err(SweepError::BadOptions));
    assert_eq!(best_tau(&dip(), 0.2, 0.1, &options), Err(SweepError::BadInterval { lo: 0.2, hi: 0.1 }));
    let singular = DelayedSecondOrder { mass: DMatrix::zeros(2, 2), ..dip() };
    assert_eq!(tau_sweep(&singular, &[0.1], &options), Err(SweepError::BadSystem));
}

/// Newton on the exact det Delta(s) (an independent check). At a (near-)
/// double root it converges only linearly, to about sqrt(eps) (1 + |s|):
/// then the last iterate is returned if the steps have fallen below 1e-7.
fn newton(system: &DelayedSecondOrder, tau: f64, mut s: C64) -> Option<C64> {
    let dde = DelayedSecondOrder { tau, ..system.clone() }.to_dde().expect("dde");
    let mut step = C64::new(f64::INFINITY, 0.0);
    for _ in 0..200 {
        let (delta, slope) = dde.characteristic(s);
        step = delta.lu().solve(&slope)?.trace().inv();
        s -= step;
        if step.norm() < 1e-12 * (1.0 + s.norm()) {
            return Some(s);
        }
    }
    (step.norm() < 1e-7).then_some(s)
}

/// The largest real part Newton finds from seeds around the DIP's double root near tau = 0.1402.
fn newton_max_near_collision(system: &DelayedSecondOrder, tau: f64) -> f64 {
    let seeds = [C64::new(-2.50, 0.0), C64::new(-2.62, 0.0), C64::new(-2.558, 0.01), C64::new(-2.5584, 0.0)];
    seeds.iter().filter_map(|&z| newton(system, tau, z)).map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn the_minimum_is_a_collision_of_two_real_roots() {
    // At the best delay a complex pair meets the real axis and splits into
    // two real roots; the abscissa has a square-root cusp there. rightmost()
    // reports real roots closer than about 4e-3 as one double root at their
    // mean; the sweep splits such clusters by Newton, so its abscissa is the
    // larger real root, as independent Newton iterations say.
    let system = dip();
    let options = SweepOptions::default();
    let (tau_best, alpha_best) = best_tau(&system, 0.1, 0.2, &options).expect("best tau");
    let taus = grid(tau_best - 2e-7, tau_best + 2e-7, 41);
    let sweep = tau_sweep(&system, &taus, &options).expect("sweep");
    let (mut engine_gap, mut worst) = (0.0_f64, 0.0_f64);
    for p in &sweep.points {
        let independent = newton_max_near_collision(&system, p.tau);
        let engine = direct_abscissa(&system, p.tau, &options);
        engine_gap = engine_gap.max(p.abscissa - engine);
        // 1e-7: the conditioning floor of a double root, sqrt(eps) (1 + |s|).
        worst = worst.max((p.abscissa - independent).abs());
        assert!(
            (p.abscissa - independent).abs() < 1e-7,
            "tau = {}: sweep {} vs Newton {independent}",
            p.tau,
            p.abscissa
        );
        assert!(p.abscissa >= alpha_best - 1e-9, "tau = {}: {} below the minimum {alpha_best}", p.tau, p.abscissa);
    }
    println!("collision: tau* = {tau_best:.10}, alpha* = {alpha_best:.10}; sweep vs Newton within {worst:.1e}");
    println!("rightmost() understates the abscissa within 2e-7 of tau* by up to {engine_gap:.2e}");
    let independent = newton_max_near_collision(&system, tau_best);
    assert!((alpha_best - independent).abs() < 1e-7, "best {alpha_best} vs Newton {independent}");
}

#[test]
fn missed_roots_are_corrected_and_backfilled() {
    // A window too narrow to see the root pair that overtakes the rightmost
    // one near tau = 4.2. Counted at every point, the pair is seen as soon
    // as it enters the window (a correction), so every point is exact; with
    // almost no periodic checks, the check that finds it counts a
    // correction and continues it back over the points continuation had
    // made, so every point is still exact.
    let mode = switching_mode();
    let direct = SweepOptions { window: 0.25, ..SweepOptions::default() };
    for certification in [Certification::Count, Certification::Periodic(1000)] {
        let options = SweepOptions { window: 0.02, certification, ..SweepOptions::default() };
        let sweep = tau_sweep(&mode, &grid(3.0, 4.5, 151), &options).expect("sweep");
        println!("{certification:?}: {} checks, {} corrections", sweep.global_checks, sweep.corrections);
        assert!(sweep.corrections >= 1);
        let worst = sweep
            .points
            .iter()
            .map(|p| (p.abscissa - direct_abscissa(&mode, p.tau, &direct)).abs())
            .fold(0.0, f64::max);
        println!("largest disagreement with rightmost(): {worst:.2e}");
        assert!(worst <= 1e-8);
    }
}

#[test]
fn counted_and_periodic_sweeps_agree_on_fig6() {
    // The certified sweep and the sweep before issue 15 (periodic checks by
    // the baseline engine), point by point.
    let taus = grid(0.0, 0.3, 301);
    let count = tau_sweep(&dip(), &taus, &SweepOptions::default()).expect("sweep");
    let old = SweepOptions {
        certification: Certification::Periodic(10),
        spectrum: designer::spectrum::SpectrumOptions {
            engine: designer::spectrum::Engine::Baseline,
            ..Default::default()
        },
        ..SweepOptions::default()
    };
    let periodic = tau_sweep(&dip(), &taus, &old).expect("sweep");
    println!(
        "counted: {} checks, {} corrections; periodic: {} checks, {} corrections",
        count.global_checks, count.corrections, periodic.global_checks, periodic.corrections
    );
    let worst =
        count.points.iter().zip(&periodic.points).map(|(a, b)| (a.abscissa - b.abscissa).abs()).fold(0.0, f64::max);
    println!("largest difference {worst:.2e}");
    assert!(worst <= 1e-10);
    assert!(count.global_checks < periodic.global_checks);
}
