//! Exact critical delays (§3.2, Eqs. 37-42) against the reference oracles
//! O3, O4 and O6 of `delay-systems-methods-and-oracles.md`, and against the
//! spectrum engine's count of unstable roots. Each test prints the computed
//! value beside the oracle.
//!
//! The reference's two-input O4 example ("mimo_crit.py", crossings at
//! omega = 0.5840123093, ...) is not reproduced: the reference text gives
//! its crossings but not its system (B, Kp, Kdp), so it cannot be
//! reconstructed. The random two-input systems below test that case instead.

use std::f64::consts::PI;
use std::time::Instant;

use designer::closed_loop::DelayedSecondOrder;
use designer::critical::{
    CriticalError, Crossing, Direction, Method, critical_delays, critical_delays_first_order, critical_delays_with,
    direction, stable_intervals,
};
use designer::spectrum::{C64, Dde, SpectrumOptions, roots_right_of};
use nalgebra::{DMatrix, dmatrix};
use rand::{RngExt, SeedableRng};

fn one(v: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, v)
}

/// `M q'' + K q + K_d q(t - tau) = 0`.
fn undamped(mass: DMatrix<f64>, stiffness: DMatrix<f64>, delayed_stiffness: DMatrix<f64>) -> DelayedSecondOrder {
    let n = mass.nrows();
    DelayedSecondOrder { mass, damping: DMatrix::zeros(n, n), stiffness, delayed_stiffness, tau: 0.0 }
}

/// The §3.2 PDP loop `M q'' + K q = B u`, `u = -Kp q - Kdp (q - q(t - tau))`:
/// `K_eff = K + B (Kp + Kdp)`, `K_d = -B Kdp`.
fn pdp(
    m: DMatrix<f64>,
    k: DMatrix<f64>,
    b: &DMatrix<f64>,
    kp: &DMatrix<f64>,
    kdp: &DMatrix<f64>,
) -> DelayedSecondOrder {
    let stiffness = k + b * (kp + kdp);
    undamped(m, stiffness, -(b * kdp))
}

/// Reference oracle O3: omega_i^2 = 1, kp = 2, kdp = 3.
fn o3_mode() -> DelayedSecondOrder {
    undamped(one(1.0), one(6.0), one(-3.0))
}

/// Reference oracle O4.
fn o4_system() -> DelayedSecondOrder {
    let m = DMatrix::from_diagonal(&nalgebra::dvector![2.0, 1.0, 1.5]);
    let k = dmatrix![3.0, -1.0, 0.0; -1.0, 2.0, -1.0; 0.0, -1.0, 1.0];
    let b = dmatrix![1.0; 0.0; 0.0];
    pdp(m, k, &b, &dmatrix![0.5, 0.2, -0.1], &dmatrix![0.3, 0.1, 0.05])
}

/// Unstable roots (Re s > 0) counted by the spectrum engine at delay tau.
/// The engine's QR iteration occasionally fails to converge on one
/// collocation matrix; the count is then taken a relative 1e-9 away.
fn unstable_count(system: &DelayedSecondOrder, tau: f64) -> usize {
    let mut last = None;
    for nudge in [0.0, 1e-9, -1e-9, 3e-9, -3e-9] {
        let mut at = system.clone();
        at.tau = tau * (1.0 + nudge);
        let dde = at.to_dde().expect("mass is invertible");
        match roots_right_of(&dde, 0.0, &SpectrumOptions::default()) {
            Ok(spectrum) => {
                assert!(spectrum.resolved, "spectrum unresolved at tau = {tau}");
                if nudge != 0.0 {
                    println!("    (engine failed at tau = {tau}: {last:?}; counted at relative offset {nudge:e})");
                }
                return spectrum.count_right_of(0.0);
            }
            Err(e) => last = Some(e),
        }
    }
    panic!("spectrum at tau = {tau}: {last:?}")
}

/// `sigma_min(Delta2(i omega, tau))` over the size of its terms,
/// `Delta2(s) = M s^2 + C s + K + K_d e^{-s tau}`.
fn relative_sigma_min(system: &DelayedSecondOrder, c: &Crossing) -> f64 {
    let s = C64::new(0.0, c.omega);
    let e = (-s * c.tau).exp();
    let cx = |m: &DMatrix<f64>| m.map(C64::from);
    let delta = cx(&system.mass) * (s * s)
        + cx(&system.damping) * s
        + cx(&system.stiffness)
        + cx(&system.delayed_stiffness) * e;
    let scale = c.omega * c.omega * system.mass.norm()
        + c.omega * system.damping.norm()
        + system.stiffness.norm()
        + system.delayed_stiffness.norm();
    delta.svd(false, false).singular_values.min() / scale
}

/// The signed change of the unstable-root count a crossing causes.
fn jump(c: &Crossing) -> i64 {
    match c.direction {
        Direction::Destabilizing => 2,
        Direction::Stabilizing => -2,
    }
}

/// Between consecutive critical delays, the engine's unstable-root count at
/// the midpoints must change by the reported directions (+-2 each).
fn assert_counts_consistent(system: &DelayedSecondOrder, crossings: &[Crossing], tau_max: f64) {
    let mut taus: Vec<f64> = crossings.iter().map(|c| c.tau).collect();
    taus.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * *b);
    let mut edges = vec![0.0];
    edges.extend(&taus);
    edges.push(tau_max);
    let counts: Vec<i64> = edges.windows(2).map(|w| unstable_count(system, 0.5 * (w[0] + w[1])) as i64).collect();
    for (i, tau) in taus.iter().enumerate() {
        let expected: i64 = crossings.iter().filter(|c| (c.tau - tau).abs() <= 1e-12 * tau).map(jump).sum();
        println!("    tau = {tau:>14.10}: unstable {} -> {} (reported jump {expected:+})", counts[i], counts[i + 1]);
        assert_eq!(counts[i + 1] - counts[i], expected, "count change at tau = {tau}");
    }
}

#[test]
fn o3_single_mode_crossings_directions_and_first_interval() {
    let mode = o3_mode();
    let crossings = critical_delays(&mode, 5.0).expect("critical delays");
    let (w1, w2) = (3.0_f64.sqrt(), 3.0);
    // tau = 2 l pi / sqrt 3 (z = +1, sign -kdp) and (2 l + 1) pi / 3 (z = -1, sign +kdp).
    let expected = [
        (PI / 3.0, w2, Direction::Destabilizing),
        (PI, w2, Direction::Destabilizing),
        (2.0 * PI / w1, w1, Direction::Stabilizing),
    ];
    assert_eq!(crossings.len(), expected.len(), "{crossings:?}");
    for (c, (tau, omega, dir)) in crossings.iter().zip(expected) {
        println!(
            "O3: tau = {:.15} (oracle {tau:.15}), omega = {:.15} (oracle {omega:.15}), {:?} (oracle {dir:?}), ds/dtau = {:.6e}",
            c.tau, c.omega, c.direction, c.ds_dtau
        );
        assert!((c.tau - tau).abs() < 1e-12 && (c.omega - omega).abs() < 1e-12);
        assert_eq!(c.direction, dir);
        // Closed form of Eq. (34) for s^2 + 6 - 3 e^{-s tau}: ds/dtau = -3 s e / (2 s + 3 tau e).
        let s = C64::new(0.0, omega);
        let e = (-s * tau).exp();
        let exact = -(s * e * 3.0) / (s * 2.0 + e * (3.0 * tau));
        assert!((c.ds_dtau - exact).norm() < 1e-12 * exact.norm(), "{} vs {exact}", c.ds_dtau);
    }
    let intervals = stable_intervals(&mode, &crossings, 5.0, &SpectrumOptions::default()).expect("intervals");
    println!("O3: stable intervals up to 5: {intervals:?} (oracle starts with (0, {:.12}))", PI / 3.0);
    assert!(intervals[0].0 == 0.0 && (intervals[0].1 - PI / 3.0).abs() < 1e-12);
    // Lemma 1 (oracle O3): the next triangle (m = 2) needs 2 pi / sqrt 3 < tau < pi: empty.
    assert_eq!(intervals.len(), 1);
    for c in &crossings {
        let (before, after) = (unstable_count(&mode, c.tau - 1e-6), unstable_count(&mode, c.tau + 1e-6));
        println!("O3: unstable roots at tau -+ 1e-6 around {:.10}: {before} -> {after}", c.tau);
        assert_eq!(after as i64 - before as i64, jump(c));
    }
}

#[test]
fn o4_three_dof_rank_one_crossings_match_oracle_and_sweep() {
    let system = o4_system();
    let crossings = critical_delays(&system, 20.0).expect("critical delays");
    let oracle = [
        (0.463756388397, 13.5484609256),
        (1.217126647921, 5.1623101983),
        (1.649302701692, 3.8096010518),
        (0.496587922431, 6.3263573512),
        (1.311821539704, 2.3948323446),
        (1.658068560081, 1.8947302477),
    ];
    for (omega, tau) in oracle {
        let c = crossings
            .iter()
            .min_by(|a, b| ((a.tau - tau).abs()).total_cmp(&(b.tau - tau).abs()))
            .expect("some crossing");
        println!(
            "O4: omega = {:.12} (oracle {omega:.12}), tau = {:.10} (oracle {tau:.10}), {:?}, sigma_min rel = {:.1e}",
            c.omega,
            c.tau,
            c.direction,
            relative_sigma_min(&system, c)
        );
        assert!((c.omega - omega).abs() < 1e-9 && (c.tau - tau).abs() < 1e-9);
        assert!(relative_sigma_min(&system, c) < 1e-14);
    }
    // Oracle O4's sensitivities at tau = 0 (Eq. 35): the z = +1 roots are the
    // roots of the tau = 0 loop.
    for (omega, sensitivity) in
        [(1.649302701692, -0.005773257), (1.217126647921, -0.059745214), (0.463756388397, -0.009481529)]
    {
        let ds = direction::second_order(&system, omega, 0.0).expect("simple root");
        println!("O4: ds/dtau at tau = 0, omega = {omega}: {ds:.9} (oracle {sensitivity})");
        assert!((ds - C64::new(sensitivity, 0.0)).norm() < 2e-9);
    }
    // The general phase sweep must agree with the exact factorization.
    let sweep = critical_delays_with(&system, 20.0, Method::PhaseSweep).expect("sweep");
    assert_eq!(sweep.len(), crossings.len());
    let (mut d_tau, mut d_omega) = (0.0_f64, 0.0_f64);
    for (a, b) in crossings.iter().zip(&sweep) {
        d_tau = d_tau.max((a.tau - b.tau).abs());
        d_omega = d_omega.max((a.omega - b.omega).abs());
        assert_eq!(a.direction, b.direction);
        assert!((a.ds_dtau - b.ds_dtau).norm() < 1e-9 * a.ds_dtau.norm().max(1.0));
    }
    println!(
        "O4: {} crossings up to tau = 20; sweep vs exact: max |d tau| = {d_tau:.1e}, max |d omega| = {d_omega:.1e}",
        sweep.len()
    );
    assert!(d_tau < 1e-9 && d_omega < 1e-9);
    // Lemma 2 against central differences of the engine's root near i omega.
    let mut worst = 0.0_f64;
    for c in &crossings {
        let root_at = |tau: f64| {
            let mut at = system.clone();
            at.tau = tau;
            let dde = at.to_dde().expect("mass is invertible");
            let spectrum = roots_right_of(&dde, -0.01, &SpectrumOptions::default()).expect("spectrum");
            let target = C64::new(0.0, c.omega);
            spectrum
                .roots
                .iter()
                .map(|r| r.s)
                .min_by(|a, b| (a - target).norm().total_cmp(&(b - target).norm()))
                .expect("root")
        };
        let h = 1e-5;
        let fd = (root_at(c.tau + h) - root_at(c.tau - h)) / (2.0 * h);
        worst = worst.max((fd - c.ds_dtau).norm() / c.ds_dtau.norm());
    }
    println!("O4: ds/dtau vs central differences of the engine's root (h = 1e-5): worst relative error {worst:.1e}");
    assert!(worst < 1e-6);
    let intervals = stable_intervals(&system, &crossings, 20.0, &SpectrumOptions::default()).expect("intervals");
    println!("O4: stable intervals up to 20: {intervals:?}");
    assert_eq!(intervals.first().map(|i| i.0), Some(0.0));
    assert_counts_consistent(&system, &crossings, 20.0);
}

#[test]
fn o6_first_order_benchmark() {
    let a0 = dmatrix![-2.0, 0.0; 0.0, -0.9];
    let a1 = dmatrix![-1.0, 0.0; -1.0, -1.0];
    let crossings = critical_delays_first_order(&a0, &a1, 10.0).expect("critical delays");
    let c = crossings[0];
    println!(
        "O6: tau* = {:.12} (oracle 6.172581371221), omega* = {:.12} (oracle {:.12}), {:?}, ds/dtau = {:.6e}",
        c.tau,
        c.omega,
        0.19_f64.sqrt(),
        c.direction,
        c.ds_dtau
    );
    assert!((c.tau - 6.172581371221).abs() < 1e-9 && (c.omega - 0.19_f64.sqrt()).abs() < 1e-9);
    assert_eq!(c.direction, Direction::Destabilizing);
    assert_eq!(crossings.len(), 1, "{crossings:?}");
    let count = |tau: f64| {
        let dde = Dde { a0: a0.clone(), delayed: vec![(tau, a1.clone())] };
        roots_right_of(&dde, 0.0, &SpectrumOptions::default()).expect("spectrum").count_right_of(0.0)
    };
    let (before, after) = (count(c.tau * (1.0 - 1e-4)), count(c.tau * (1.0 + 1e-4)));
    println!("O6: unstable roots at tau*(1 -+ 1e-4): {before} -> {after}");
    assert_eq!((before, after), (0, 2));
}

/// A random 3-DOF loop with two inputs and non-symmetric gains: rank K_d = 2.
fn random_two_input(seed: u64) -> DelayedSecondOrder {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
    let m = DMatrix::from_diagonal(&nalgebra::dvector![r(0.5, 2.0), r(0.5, 2.0), r(0.5, 2.0)]);
    let a = DMatrix::from_fn(3, 3, |_, _| r(-1.0, 1.0));
    let k = &a * a.transpose() + DMatrix::identity(3, 3) * 0.5;
    let b = DMatrix::from_fn(3, 2, |_, _| r(-1.0, 1.0));
    let kp = DMatrix::from_fn(2, 3, |_, _| r(-0.3, 0.3));
    let kdp = DMatrix::from_fn(2, 3, |_, _| r(-0.4, 0.4));
    pdp(m, k, &b, &kp, &kdp)
}

#[test]
fn random_two_input_sweep_residuals_and_engine_counts() {
    let tau_max = 12.0;
    let mut complex_z = 0;
    let mut total = 0;
    for seed in [1_u64, 2, 3] {
        let system = random_two_input(seed);
        let crossings = match critical_delays(&system, tau_max) {
            Ok(c) => c,
            Err(e) => panic!("seed {seed}: {e}"),
        };
        let worst = crossings.iter().map(|c| relative_sigma_min(&system, c)).fold(0.0, f64::max);
        let non_real = crossings.iter().filter(|c| C64::from_polar(1.0, -c.omega * c.tau).im.abs() > 1e-6).count();
        println!(
            "seed {seed}: {} crossings up to tau = {tau_max} ({non_real} with complex z), worst relative sigma_min = {worst:.1e}",
            crossings.len()
        );
        assert!(worst < 1e-10);
        assert_counts_consistent(&system, &crossings, tau_max);
        complex_z += non_real;
        total += crossings.len();
    }
    println!("{complex_z} of {total} crossings have z = e^(-i omega tau) off the real axis");
    assert!(complex_z > 0, "the two-input cases should exercise complex z");
}

#[test]
fn damped_rank_one_loop_uses_the_sweep_consistently() {
    // O4 with light damping: the exact z = +-1 path no longer applies.
    let mut system = o4_system();
    system.damping = DMatrix::from_diagonal(&nalgebra::dvector![0.02, 0.0, 0.01]);
    let crossings = critical_delays(&system, 15.0).expect("critical delays");
    let worst = crossings.iter().map(|c| relative_sigma_min(&system, c)).fold(0.0, f64::max);
    println!("damped O4: {} crossings up to tau = 15, worst relative sigma_min = {worst:.1e}", crossings.len());
    assert!(!crossings.is_empty() && worst < 1e-10);
    assert_counts_consistent(&system, &crossings, 15.0);
    assert!(matches!(
        critical_delays_with(&system, 15.0, Method::RankOne),
        Err(CriticalError::RankOneInapplicable { damped: true, rank: 1 })
    ));
}

/// A random n-DOF chain with two inputs.
fn random_chain(n: usize, seed: u64) -> DelayedSecondOrder {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
    let m = DMatrix::from_fn(n, n, |i, j| if i == j { r(1.0, 2.0) } else { 0.0 });
    let k = DMatrix::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 2.5,
        1 => -1.0,
        _ => 0.0,
    });
    let b = DMatrix::from_fn(n, 2, |_, _| r(-1.0, 1.0));
    let kp = DMatrix::from_fn(2, n, |_, _| r(-0.2, 0.2));
    let kdp = DMatrix::from_fn(2, n, |_, _| r(-0.2, 0.2));
    pdp(m, k, &b, &kp, &kdp)
}

#[test]
fn timing_of_the_phase_sweep() {
    for (label, system) in [("2-DOF (DIP-sized)", random_chain(2, 7)), ("10-DOF", random_chain(10, 7))] {
        let start = Instant::now();
        let crossings = critical_delays_with(&system, 10.0, Method::PhaseSweep).expect("sweep");
        let elapsed = start.elapsed();
        let worst = crossings.iter().map(|c| relative_sigma_min(&system, c)).fold(0.0, f64::max);
        println!(
            "timing: {label} phase sweep, tau_max = 10: {} crossings in {:.1} ms (worst relative sigma_min {worst:.1e})",
            crossings.len(),
            elapsed.as_secs_f64() * 1e3
        );
        assert!(worst < 1e-10);
    }
    let system = o4_system();
    let start = Instant::now();
    let exact = critical_delays(&system, 10.0).expect("exact");
    let t_exact = start.elapsed();
    let start = Instant::now();
    let sweep = critical_delays_with(&system, 10.0, Method::PhaseSweep).expect("sweep");
    let t_sweep = start.elapsed();
    println!(
        "timing: O4 3-DOF rank one: exact {} crossings in {:.2} ms, sweep {} in {:.1} ms",
        exact.len(),
        t_exact.as_secs_f64() * 1e3,
        sweep.len(),
        t_sweep.as_secs_f64() * 1e3
    );
}

#[test]
fn errors_name_what_is_wrong() {
    let mode = o3_mode();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(critical_delays(&mode, bad), Err(CriticalError::BadTauMax(_))), "{bad}");
    }
    let mut shape = mode.clone();
    shape.stiffness = DMatrix::zeros(2, 2);
    let err = critical_delays(&shape, 1.0).expect_err("shape");
    println!("error: {err}");
    assert!(matches!(err, CriticalError::Shape { rows: 2, cols: 2, expected: 1, .. }));
    let mut nan = mode.clone();
    nan.delayed_stiffness[(0, 0)] = f64::NAN;
    assert!(matches!(critical_delays(&nan, 1.0), Err(CriticalError::NonFinite(_))));
    let empty = undamped(DMatrix::zeros(0, 0), DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
    assert!(matches!(critical_delays(&empty, 1.0), Err(CriticalError::Empty)));
    let singular = undamped(dmatrix![1.0, 0.0; 0.0, 0.0], DMatrix::identity(2, 2), DMatrix::identity(2, 2));
    assert!(matches!(critical_delays(&singular, 1.0), Err(CriticalError::SingularMass)));
    // det(K + K_d) = 0: s = 0 for every delay, by either path.
    let zero = undamped(one(1.0), one(3.0), one(-3.0));
    for method in [Method::Auto, Method::PhaseSweep] {
        let err = critical_delays_with(&zero, 5.0, method).expect_err("root at zero");
        println!("error ({method:?}): {err}");
        assert!(matches!(err, CriticalError::RootAtZero { .. }));
    }
    // Mode 2 is not reached by the delayed term: s = 3i for every delay.
    let blind = undamped(DMatrix::identity(2, 2), dmatrix![4.0, 0.0; 0.0, 9.0], dmatrix![-1.0, 0.0; 0.0, 0.0]);
    for method in [Method::Auto, Method::PhaseSweep] {
        let err = critical_delays_with(&blind, 5.0, method).expect_err("fixed root");
        println!("error ({method:?}): {err}");
        assert!(matches!(err, CriticalError::FixedImaginaryRoot { omega } if (omega - 3.0).abs() < 1e-9));
    }
    // No delayed term: undamped it has fixed imaginary roots, damped none.
    let no_delay = undamped(one(1.0), one(4.0), one(0.0));
    assert!(matches!(critical_delays(&no_delay, 5.0), Err(CriticalError::FixedImaginaryRoot { .. })));
    let mut damped = no_delay.clone();
    damped.damping = one(0.5);
    assert_eq!(critical_delays(&damped, 5.0), Ok(vec![]));
    let two_input = random_two_input(1);
    assert!(matches!(
        critical_delays_with(&two_input, 5.0, Method::RankOne),
        Err(CriticalError::RankOneInapplicable { damped: false, rank: 2 })
    ));
    let a0 = DMatrix::identity(2, 2) * -1.0;
    let err = critical_delays_first_order(&a0, &DMatrix::zeros(3, 2), 1.0).expect_err("shape");
    println!("error: {err}");
    assert!(matches!(err, CriticalError::Shape { name: "A1", .. }));
    let bad_crossing =
        Crossing { tau: f64::NAN, omega: 1.0, direction: Direction::Stabilizing, ds_dtau: C64::new(0.0, 0.0) };
    assert!(matches!(
        stable_intervals(&mode, &[bad_crossing], 5.0, &SpectrumOptions::default()),
        Err(CriticalError::BadCrossing(_))
    ));
}

#[test]
fn random_first_order_systems_counts_match_directions() {
    let tau_max = 10.0;
    let mut total = 0;
    for seed in 200..230_u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
        let n = 2 + (seed % 3) as usize;
        let a0 = DMatrix::from_fn(n, n, |i, j| r(-1.0, 1.0) - if i == j { 1.0 } else { 0.0 });
        let a1 = DMatrix::from_fn(n, n, |_, _| r(-1.0, 1.0));
        let crossings = critical_delays_first_order(&a0, &a1, tau_max).expect("critical delays");
        total += crossings.len();
        let count = |tau: f64| {
            let mut last = None;
            for nudge in [0.0, 1e-9, -1e-9] {
                let dde = Dde { a0: a0.clone(), delayed: vec![(tau * (1.0 + nudge), a1.clone())] };
                match roots_right_of(&dde, 0.0, &SpectrumOptions::default()) {
                    Ok(spectrum) => return spectrum.count_right_of(0.0) as i64,
                    Err(e) => last = Some(e),
                }
            }
            panic!("spectrum at tau = {tau}: {last:?}")
        };
        let mut edges = vec![0.0];
        edges.extend(crossings.iter().map(|c| c.tau));
        edges.push(tau_max);
        let counts: Vec<i64> = edges.windows(2).map(|w| count(0.5 * (w[0] + w[1]))).collect();
        for (i, c) in crossings.iter().enumerate() {
            assert_eq!(counts[i + 1] - counts[i], jump(c), "seed {seed}, tau = {}", c.tau);
        }
    }
    println!("30 random first-order systems (2-4 states): {total} crossings, every count change matches its direction");
}
