use nalgebra::DMatrix;

use super::moments::{Mode, second_moment, stein};
use super::*;

fn double_integrator() -> LinearPlant {
    let one = DMatrix::from_element(1, 1, 1.0);
    LinearPlant { mass: one.clone(), damping: DMatrix::zeros(1, 1), stiffness: DMatrix::zeros(1, 1), input: one }
}

/// q'' = u: Γ(t) = [t²/2; t], and a switch at L splits Γ(h) into
/// `Φ(h - L) Γ(L)` (before) and `Γ(h - L)` (after).
#[test]
fn hold_of_a_double_integrator_in_closed_form() {
    let (h, l) = (0.01, 0.003);
    let hold = Hold::new(&double_integrator(), h, l).expect("M = 1");
    let late = DMatrix::from_column_slice(2, 1, &[(h - l) * (h - l) / 2.0, h - l]);
    let early = DMatrix::from_column_slice(2, 1, &[l * l / 2.0 + (h - l) * l, l]);
    assert!(
        (&hold.late - &late).norm() < 1e-15 && (&hold.early - &early).norm() < 1e-15,
        "{} {}",
        hold.late,
        hold.early
    );
    assert!((&hold.phi - DMatrix::from_row_slice(2, 2, &[1.0, h, 0.0, 1.0])).norm() < 1e-15);
}

/// The Stein equation against the Kronecker form `(I - F ⊗ F) vec Σ = vec Q`.
#[test]
fn stein_matches_the_kronecker_solve() {
    let f = DMatrix::from_row_slice(3, 3, &[0.9, 0.2, 0.0, -0.3, 0.8, 0.1, 0.05, 0.0, 0.97]);
    let q = DMatrix::from_row_slice(3, 3, &[1.0, 0.2, 0.0, 0.2, 2.0, 0.1, 0.0, 0.1, 0.5]);
    let sigma = stein(&f, &q).expect("stable");
    let lhs = DMatrix::identity(9, 9) - f.kronecker(&f);
    let vec = lhs.lu().solve(&DMatrix::from_column_slice(9, 1, q.as_slice())).expect("regular");
    let want = DMatrix::from_column_slice(3, 3, vec.as_slice());
    assert!((&sigma - &want).norm() < 1e-12 * want.norm(), "{sigma} vs {want}");
    assert!(stein(&(f * 1.2), &q).is_none(), "unstable");
}

/// A jump-linear system against its Kronecker form
/// `(I - Σ p_i F_i ⊗ F_i) vec Σ = vec Σ p_i G_i W G_iᵀ`, and one that is
/// stable in every mode's mean but not in mean square.
#[test]
fn second_moment_matches_the_kronecker_solve() {
    let f0 = DMatrix::from_row_slice(2, 2, &[0.95, 0.1, -0.1, 0.9]);
    let f1 = DMatrix::from_row_slice(2, 2, &[1.05, 0.3, 0.0, 0.7]);
    let (g0, g1) = (DMatrix::from_row_slice(2, 1, &[1.0, 0.5]), DMatrix::from_row_slice(2, 1, &[0.0, 1.0]));
    let w = DMatrix::from_element(1, 1, 2.0);
    let p = 0.2;
    let modes = [Mode { probability: 1.0 - p, f: &f0, g: &g0 }, Mode { probability: p, f: &f1, g: &g1 }];
    let sigma = second_moment(&modes, &w).expect("mean-square stable");
    let lhs = DMatrix::identity(4, 4) - f0.kronecker(&f0) * (1.0 - p) - f1.kronecker(&f1) * p;
    let q = &g0 * &w * g0.transpose() * (1.0 - p) + &g1 * &w * g1.transpose() * p;
    let vec = lhs.lu().solve(&DMatrix::from_column_slice(4, 1, q.as_slice())).expect("regular");
    let want = DMatrix::from_column_slice(2, 2, vec.as_slice());
    assert!((&sigma - &want).norm() < 1e-10 * want.norm(), "{sigma} vs {want}");
    // Scalar: σ = g² w / (1 - p0 a² - p1 b²) needs p0 a² + p1 b² < 1.
    let (a, b) = (DMatrix::from_element(1, 1, 0.5), DMatrix::from_element(1, 1, 2.0));
    let g = DMatrix::from_element(1, 1, 1.0);
    let fine = [Mode { probability: 0.9, f: &a, g: &g }, Mode { probability: 0.1, f: &b, g: &g }];
    let s = second_moment(&fine, &w).expect("0.9 · 0.25 + 0.1 · 4 < 1")[(0, 0)];
    assert!((s - 2.0 / 0.375).abs() < 1e-10, "{s}");
    let unstable = [Mode { probability: 0.7, f: &a, g: &g }, Mode { probability: 0.3, f: &b, g: &g }];
    assert!(second_moment(&unstable, &w).is_none(), "0.7 · 0.25 + 0.3 · 4 > 1");
}

/// A timing model's misses, with the misses that a command late by more
/// than a tick forces on the next ones (in-order arrivals): late by 1.5
/// ticks forces one, by 2.5 ticks two.
#[test]
fn a_model_counts_the_misses_a_late_command_forces() {
    use wire::timing_model::{Distribution, Misses, TimingModel};
    let model = |late_us: f64| TimingModel {
        note: String::new(),
        latency_us: Distribution::constant(100.0),
        misses: Some(Misses { probability: 0.01, late_by_us: Distribution::constant(late_us) }),
        stalls: None,
    };
    for (late_us, scale, want) in [(500.0, 1.0, 0.01), (1500.0, 1.0, 0.02), (2500.0, 1.0, 0.03), (1500.0, 2.0, 0.08)] {
        let t = LoopTiming::of_model(&model(late_us), scale, 1e-3, 16);
        assert!((t.miss_probability - want).abs() < 1e-15, "late by {late_us} us at {scale}x: {}", t.miss_probability);
        assert!(t.latencies.iter().all(|&(_, l)| (l - 1e-4 * scale).abs() < 1e-15));
    }
}
