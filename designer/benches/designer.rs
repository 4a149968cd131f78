//! Criterion benchmarks of the designer's numerics (Liu & Hu 2008).
//!
//! Groups (run one with `cargo bench -p designer --bench designer -- <group>`):
//!
//! * `fig6_sweep`: [`tau_sweep`] over 301 delays in `[0, 0.3]` on the paper's
//!   double inverted pendulum (DIP) closed loop, §4.2, Fig. 6.
//! * `chain50_spectrum`: one [`rightmost`] call (window 0.1) on a 50-DOF
//!   mass-spring chain with one delayed input (a 100-dimensional DDE), and
//!   the eigen-decompositions of its collocation matrices on their own. One
//!   call takes minutes, so it is timed once (not looped by criterion);
//!   `DESIGNER_BENCH_BREAKDOWN=1` also times each collocation eigenproblem
//!   it solves (another ~2.5 min), to show where the time goes.
//! * `care`: [`care`] on the DIP's 4-state LQR problem (Eqs. 57-58) and on
//!   random 40- and 100-state systems.
//! * `lyap`: [`lyap`] on random stable 40- and 100-state matrices.
//! * `critical_delays`: [`critical_delays`] on the DIP closed loop up to 1 s.
//! * `mode_unstable_roots`: [`ModalEquation::unstable_roots`] of one mode, the
//!   unit cost of one stability-chart grid point.
//! * `noise_covariance`: [`covariance`], the steady-state RMS of the DIP
//!   under the paper's PDP at 1 kHz (the frequency integral of H S Hᴴ, with
//!   its stability check), the noise benchmark's prediction.
//!
//! Every group prints the sizes of the problems it times (and, for the
//! spectrum computations, the collocation sizes the engine chose) before the
//! measurements.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use designer::care::care;
use designer::closed_loop::DelayedSecondOrder;
use designer::critical::critical_delays;
use designer::lyapunov::{self, lyap};
use designer::mode::ModalEquation;
use designer::noise::{Feedback, SensorNoise, covariance};
use designer::spectrum::{Dde, SpectrumOptions, collocation, rightmost};
use designer::sweep::{SweepOptions, tau_sweep};
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seed of every random system.
const SEED: u64 = 2008;

// ---------------------------------------------------------------------------
// Systems
// ---------------------------------------------------------------------------

#[path = "../tests/common/paper_dip.rs"]
mod paper_dip;

use paper_dip::{b_tilde, k_tilde};

/// The paper's DIP loop at its chosen delay, tau = 0.14 s.
fn dip_closed_loop() -> DelayedSecondOrder {
    paper_dip::closed_loop(0.14)
}

/// Eq. (58): `A_s = [[0, I], [-K̃, 0]]`, `B_s = [0; B̃]`.
fn dip_state_space() -> (DMatrix<f64>, DMatrix<f64>) {
    let mut a = DMatrix::zeros(4, 4);
    a.view_mut((0, 2), (2, 2)).fill_diagonal(1.0);
    a.view_mut((2, 0), (2, 2)).copy_from(&(-k_tilde()));
    let mut b = DMatrix::zeros(4, 1);
    b.view_mut((2, 0), (2, 1)).copy_from(&b_tilde());
    (a, b)
}

/// Degrees of freedom of the chain.
const CHAIN_DOF: usize = 50;
/// Delay of the chain's PDP loop, s.
const CHAIN_TAU: f64 = 0.5;
/// Gains of the chain's PDP law `u = -P q - D q(t - τ)` (on mass 1 only).
const CHAIN_P: f64 = 0.5;
const CHAIN_D: f64 = -0.3;

/// 50 unit masses, unit springs, both ends fixed to walls (so K is the full
/// tridiagonal `[-1, 2, -1]`, positive definite: the open loop has 50
/// undamped modes with frequencies `2 sin(j π / 102)`), force on mass 1,
/// PDP law `u = -P q - D q(t - τ)` with `P = 0.5 e1ᵀ`, `D = -0.3 e1ᵀ`, τ = 0.5:
/// `q'' + (K + B P) q + B D q(t - τ) = 0`. `D < 0` because for slow modes
/// `-D q(t - τ) ≈ -D q + D τ q'`: the delayed term damps only when `D < 0`
/// (with `D = +0.3` the loop is unstable, abscissa +2.6e-3); here the net
/// static gain is `P + D = 0.2` and every mode is damped, if barely (the
/// abscissa is about -8e-6, and all 100 roots lie within the window).
fn chain_closed_loop() -> DelayedSecondOrder {
    let n = CHAIN_DOF;
    let k = DMatrix::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 2.0,
        1 => -1.0,
        _ => 0.0,
    });
    let mut b = DMatrix::zeros(n, 1);
    b[(0, 0)] = 1.0;
    let mut p = DMatrix::zeros(1, n);
    p[(0, 0)] = CHAIN_P;
    let mut d = DMatrix::zeros(1, n);
    d[(0, 0)] = CHAIN_D;
    DelayedSecondOrder {
        mass: DMatrix::identity(n, n),
        damping: DMatrix::zeros(n, n),
        stiffness: &k + &b * &p,
        delayed_stiffness: &b * &d,
        tau: CHAIN_TAU,
    }
}

fn uniform(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
}

fn spectral_abscissa(a: &DMatrix<f64>) -> f64 {
    a.complex_eigenvalues().iter().map(|s| s.re).fold(f64::NEG_INFINITY, f64::max)
}

/// A random `n`-state, 3-input system: entries uniform in `[-1, 1]`, `A`
/// scaled to spectral radius about 1 (circular law) and shifted by `-0.5 I`,
/// so that a few modes stay unstable; a random `B` with 3 columns makes
/// `(A, B)` controllable with probability one (and `care` checks
/// stabilizability itself, by PBH tests: the bench asserts it succeeds).
fn random_lqr_problem(n: usize, rng: &mut ChaCha8Rng) -> (DMatrix<f64>, DMatrix<f64>) {
    let a = uniform(rng, n, n) * (3.0 / n as f64).sqrt() - DMatrix::identity(n, n) * 0.5;
    let b = uniform(rng, n, 3);
    (a, b)
}

/// A random stable `n x n` matrix: uniform entries shifted so that the
/// spectral abscissa is -1.
fn random_stable(n: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
    let r = uniform(rng, n, n) * (3.0 / n as f64).sqrt();
    let shift = spectral_abscissa(&r) + 1.0;
    r - DMatrix::identity(n, n) * shift
}

/// The benchmark groups of this file.
const GROUPS: [&str; 7] =
    ["fig6_sweep", "chain50_spectrum", "care", "lyap", "critical_delays", "mode_unstable_roots", "noise_covariance"];

/// Whether the command line's filter can select benchmarks of `group`, so
/// that a filtered run skips the (sometimes slow) one-shot set-up and
/// reporting of the other groups. The filter is taken as a substring or as a
/// `group/...` prefix; when it matches no group that way (e.g. a regex), every
/// group is set up and criterion does the filtering.
fn selected(group: &str) -> bool {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut filters = Vec::new();
    let mut skip_value = false;
    for a in &args {
        if skip_value {
            skip_value = false;
        } else if a.starts_with("--") {
            // Options of criterion that take a separate value.
            skip_value = !a.contains('=')
                && matches!(
                    a.as_str(),
                    "--save-baseline"
                        | "--baseline"
                        | "--baseline-lenient"
                        | "--load-baseline"
                        | "--sample-size"
                        | "--warm-up-time"
                        | "--measurement-time"
                        | "--nresamples"
                        | "--noise-threshold"
                        | "--confidence-level"
                        | "--significance-level"
                        | "--profile-time"
                        | "--color"
                        | "--format"
                        | "--plotting-backend"
                        | "--output-format"
                        | "--logfile"
                );
        } else if !a.starts_with('-') {
            filters.push(a.as_str());
        }
    }
    let matches = |g: &str, f: &str| g.contains(f) || f.starts_with(&format!("{g}/"));
    match filters.first() {
        None => true,
        Some(f) if GROUPS.iter().any(|g| matches(g, f)) => matches(group, f),
        Some(_) => true,
    }
}

// ---------------------------------------------------------------------------
// Benchmarks
// ---------------------------------------------------------------------------

/// 1. Fig. 6: the spectral abscissa over 301 delays in `[0, 0.3]`.
fn fig6_sweep(c: &mut Criterion) {
    if !selected("fig6_sweep") {
        return;
    }
    let system = dip_closed_loop();
    let taus: Vec<f64> = (0..=300).map(|i| 0.3 * i as f64 / 300.0).collect();
    let options = SweepOptions::default();
    let dde = system.to_dde().expect("dde");
    let start = Instant::now();
    let sweep = tau_sweep(&system, &taus, &options).expect("sweep");
    let once = start.elapsed();
    let best = sweep.points.iter().min_by(|a, b| a.abscissa.total_cmp(&b.abscissa)).expect("points");
    let check = rightmost(&dde, options.window, &options.spectrum).expect("spectrum at 0.14");
    println!(
        "[fig6_sweep] DIP: 2 DOF, DDE dimension {}, {} delays in [0, 0.3]; {} global checks, {} corrections; \
         min alpha = {:.6} at tau = {:.3}; a check at tau = 0.14: {} nodes, collocation matrix {}x{}; \
         one sweep {:.3?}",
        dde.dim(),
        sweep.points.len(),
        sweep.global_checks,
        sweep.corrections,
        best.abscissa,
        best.tau,
        check.nodes,
        check.matrix_size,
        check.matrix_size,
        once,
    );
    let mut group = c.benchmark_group("fig6_sweep");
    group.sample_size(10).measurement_time(Duration::from_secs(10)).sampling_mode(SamplingMode::Flat);
    group.bench_function("tau_sweep_301", |b| {
        b.iter(|| tau_sweep(black_box(&system), black_box(&taus), &options).expect("sweep"));
    });
    group.finish();
}

/// The collocation sizes N that `rightmost()` goes through, in order (a
/// replica of its size logic in `spectrum/mod.rs`, for the breakdown): the
/// size of its first estimate, then those of `roots_right_of()`, enlarged by
/// half until `last` or the cap `max_matrix_size / d - 1`.
fn collocation_sizes(
    dde: &Dde,
    window: f64,
    options: &SpectrumOptions,
    abscissa: f64,
    last: Option<usize>,
) -> Vec<usize> {
    let d = dde.dim();
    let tau = dde.tau_max();
    let cap = (options.max_matrix_size / d).saturating_sub(1).max(options.min_nodes);
    let first = ((1.2 * dde.root_radius(0.0) * tau).ceil() as usize + options.min_nodes)
        .min((options.max_matrix_size / d).saturating_sub(1));
    let line = abscissa - window - 0.05 * (1.0 + abscissa.abs());
    let mut n = ((1.2 * dde.root_radius(line) * tau).ceil() as usize + options.min_nodes).min(cap);
    let mut sizes = vec![first, n];
    while last.is_none_or(|l| n < l) && (n + n / 2).min(cap) != n {
        n = (n + n / 2).min(cap);
        sizes.push(n);
    }
    sizes
}

/// `collocation::approximate_roots(dde, n)` timed: the matrix build on its
/// own, then the library call (build + real Schur form, retried with looser
/// deflation thresholds when the QR iteration does not converge). Returns the
/// call's time and whether it converged.
fn timed_collocation(dde: &Dde, n: usize) -> (Duration, bool) {
    let start = Instant::now();
    let size = black_box(collocation::generator_matrix(dde, n)).nrows();
    let build = start.elapsed();
    let start = Instant::now();
    let converged = black_box(collocation::approximate_roots(dde, n)).is_some();
    let total = start.elapsed();
    let verdict = if converged { "converged" } else { "NO CONVERGENCE at any threshold" };
    println!("    N = {n:>2}: matrix {size}x{size}, build {build:.3?}; approximate_roots() {total:.3?}, {verdict}");
    (total, converged)
}

/// The unit costs behind the refinement stage of `rightmost()`, and how many
/// Newton starts it makes (a replica of the region filter of `roots_at()` in
/// `spectrum/mod.rs`): every approximation `mu` with `Re mu >= line - margin`
/// and `|mu| <= 2 R(line) + 1` starts a Newton iteration on the exact
/// characteristic matrix, each step one LU solve of `Delta(s)`; each root
/// found then costs an argument-principle circle (64+ LU solves) and a
/// residual (SVDs).
fn refinement_costs(dde: &Dde, window: f64, abscissa: f64, sizes: &[usize]) {
    let line = abscissa - window - 0.05 * (1.0 + abscissa.abs());
    let radius = 2.0 * dde.root_radius(line) + 1.0;
    let margin = 0.1 * (1.0 + line.abs());
    let mut seen = Vec::new();
    for &n in sizes.iter().skip(1) {
        if seen.contains(&n) {
            continue;
        }
        seen.push(n);
        let approx = collocation::approximate_roots(dde, n).unwrap_or_default();
        let starts = approx.iter().filter(|mu| mu.re >= line - margin && mu.norm() <= radius).count();
        println!(
            "    N = {n:>2}: {starts} Newton starts (of {} approximations) right of {line:.4} within |s| <= {radius:.3}",
            approx.len()
        );
    }
    let s = designer::spectrum::C64::new(-0.01, 1.0);
    let reps = 50;
    let start = Instant::now();
    for _ in 0..reps {
        let (delta, slope) = dde.characteristic(black_box(s));
        black_box(delta.lu().solve(&slope));
    }
    let lu = start.elapsed() / reps;
    let start = Instant::now();
    let reps = 10;
    for _ in 0..reps {
        let (delta, _) = dde.characteristic(black_box(s));
        black_box(delta.svd(false, false).singular_values.min());
        for m in std::iter::once(&dde.a0).chain(dde.delayed.iter().map(|(_, a)| a)) {
            black_box(m.clone().svd(false, false).singular_values.max());
        }
    }
    let svd = start.elapsed() / reps;
    println!(
        "    unit costs at d = {}: Delta(s) + LU solve (one Newton step / contour node) {lu:.3?}; \
         one residual (complex SVD of Delta + real SVDs of A0, A1 for the norms) {svd:.3?}",
        dde.dim()
    );
}

/// 2. One spectrum of the 50-DOF chain (window 0.1).
fn chain50_spectrum(c: &mut Criterion) {
    if !selected("chain50_spectrum") {
        return;
    }
    let system = chain_closed_loop();
    let dde = system.to_dde().expect("dde");
    let options = SpectrumOptions::default();
    let window = 0.1;
    println!(
        "[chain50_spectrum] chain of {CHAIN_DOF} unit masses (both ends fixed), P = {CHAIN_P} e1, D = {CHAIN_D} e1, \
         tau = {CHAIN_TAU}: DDE dimension {}, root radius {:.4}",
        dde.dim(),
        dde.root_radius(0.0),
    );
    let start = Instant::now();
    let result = rightmost(&dde, window, &options);
    let total = start.elapsed();
    let (abscissa, last) = match &result {
        Ok(spectrum) => {
            let roots: usize = spectrum.roots.iter().map(|r| r.multiplicity).sum();
            println!(
                "    rightmost(window {window}): nodes {}, matrix_size {}, resolved {}, {} distinct roots \
                 ({roots} with multiplicity), abscissa {:.6e}; one call {total:.3?}",
                spectrum.nodes,
                spectrum.matrix_size,
                spectrum.resolved,
                spectrum.roots.len(),
                spectrum.abscissa(),
            );
            for r in spectrum.roots.iter().take(6) {
                println!("    root {:.6} (x{}), residual {:.1e}", r.s, r.multiplicity, r.residual);
            }
            (spectrum.abscissa(), Some(spectrum.nodes))
        }
        Err(e) => {
            println!("    rightmost(window {window}) FAILED after {total:.3?}: {e}");
            // The line of `roots_right_of()` then came from the estimate;
            // the rightmost approximate eigenvalue stands in for it here.
            let n0 = collocation_sizes(&dde, window, &options, 0.0, None)[0];
            let approx = collocation::approximate_roots(&dde, n0).unwrap_or_default();
            let radius = dde.root_radius(0.0);
            let alpha = approx.iter().filter(|s| s.norm() <= radius).map(|s| s.re).fold(f64::NEG_INFINITY, f64::max);
            (if alpha.is_finite() { alpha } else { 0.0 }, None)
        }
    };
    // Where the time goes: the collocation eigenproblems `rightmost()`
    // solves, timed on their own against the whole call; the rest is Newton,
    // residual SVDs and argument-principle circles on the exact 100 x 100
    // characteristic matrix. Only the smallest size is timed unless
    // DESIGNER_BENCH_BREAKDOWN is set (the largest one alone can take minutes).
    let full = std::env::var_os("DESIGNER_BENCH_BREAKDOWN").is_some();
    let sizes = collocation_sizes(&dde, window, &options, abscissa, last);
    println!("    collocation sizes N rightmost() goes through, in order: {sizes:?}");
    let mut eigen = Duration::ZERO;
    let mut timed: Vec<(usize, Duration, bool)> = Vec::new();
    for &n in &sizes {
        if !full && timed.iter().any(|(m, _, _)| *m != n) {
            println!("    (set DESIGNER_BENCH_BREAKDOWN=1 to time the larger collocation sizes too)");
            break;
        }
        let t = match timed.iter().find(|(m, _, _)| *m == n) {
            Some(&(_, t, _)) => t,
            None => {
                let (t, ok) = timed_collocation(&dde, n);
                timed.push((n, t, ok));
                t
            }
        };
        eigen += t;
        if !timed.iter().any(|(m, _, ok)| *m == n && *ok) {
            break; // rightmost() stops at the first size whose QR fails
        }
    }
    if full {
        refinement_costs(&dde, window, abscissa, &sizes);
    }
    let rest = if full {
        "Newton / residual SVDs / argument-principle circles"
    } else {
        "the untimed larger eigenproblems, Newton / residual SVDs / argument-principle circles"
    };
    println!(
        "    collocation eigenproblems timed: {eigen:.3?} of the call's {total:.3?} ({:.0}%); the rest ({rest}) {:.3?}",
        100.0 * eigen.as_secs_f64() / total.as_secs_f64(),
        total.saturating_sub(eigen),
    );

    let mut group = c.benchmark_group("chain50_spectrum");
    group.sample_size(10).sampling_mode(SamplingMode::Flat);
    if result.is_ok() && total <= Duration::from_secs(30) {
        group.measurement_time(total.mul_f64(12.0).max(Duration::from_secs(3)));
        group.bench_function("rightmost_w0.1", |b| {
            b.iter(|| rightmost(black_box(&dde), window, &options).expect("spectrum"));
        });
    } else {
        println!(
            "    rightmost() is not looped by criterion (failed, or > 30 s per call): the single-shot times above stand"
        );
    }
    // The largest collocation eigen-decomposition that converges, alone.
    if let Some(&(n, t, _)) =
        timed.iter().filter(|(_, t, ok)| *ok && *t <= Duration::from_secs(10)).max_by_key(|(n, _, _)| *n)
    {
        // Flat sampling, one iteration per sample (criterion warns that 10
        // samples need a little more than the target time; that is intended).
        group.measurement_time(t.mul_f64(9.0).max(Duration::from_secs(3)));
        group.bench_function(format!("collocation_eigenvalues_N{n}_size{}", dde.dim() * (n + 1)), |b| {
            b.iter(|| collocation::approximate_roots(black_box(&dde), n).expect("eigenvalues"));
        });
    }
    group.finish();
}

/// 3. The Riccati equation: the DIP's LQR problem and two random ones.
fn riccati(c: &mut Criterion) {
    if !selected("care") {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let (a4, b4) = dip_state_space();
    let (a40, b40) = random_lqr_problem(40, &mut rng);
    let (a100, b100) = random_lqr_problem(100, &mut rng);
    let r = DMatrix::identity(1, 1);
    let r3 = DMatrix::identity(3, 3);
    let problems = [("dip_4", &a4, &b4, &r), ("random_40", &a40, &b40, &r3), ("random_100", &a100, &b100, &r3)];
    let mut group = c.benchmark_group("care");
    group.sample_size(20).measurement_time(Duration::from_secs(5));
    for (name, a, b, r) in problems {
        let n = a.nrows();
        let q = DMatrix::identity(n, n);
        let unstable = a.complex_eigenvalues().iter().filter(|s| s.re >= 0.0).count();
        let sol = care(a, b, &q, r).expect("care");
        println!(
            "[care/{name}] A {n}x{n}, B {n}x{}, Hamiltonian {}x{}, {unstable} unstable open-loop modes; \
             residual {:.1e}, slowest closed-loop eigenvalue {:.4}",
            b.ncols(),
            2 * n,
            2 * n,
            sol.residual,
            sol.closed_loop[0],
        );
        group.bench_function(name, |bench| {
            bench.iter(|| care(black_box(a), black_box(b), &q, r).expect("care"));
        });
    }
    group.finish();
}

/// 4. The Lyapunov equation on random stable 40- and 100-state matrices.
fn lyapunov_bench(c: &mut Criterion) {
    if !selected("lyap") {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED + 1);
    let mut group = c.benchmark_group("lyap");
    group.sample_size(20).measurement_time(Duration::from_secs(4));
    for n in [40, 100] {
        let a = random_stable(n, &mut rng);
        let q = DMatrix::identity(n, n);
        let x = lyap(&a, &q).expect("lyap");
        println!("[lyap/random_{n}] A {n}x{n}, Q = I; residual {:.1e}", lyapunov::residual(&a, &x, &q));
        group.bench_function(format!("random_{n}"), |bench| {
            bench.iter(|| lyap(black_box(&a), black_box(&q)).expect("lyap"));
        });
    }
    group.finish();
}

/// 5. Critical delays of the DIP closed loop up to 1 s.
fn critical(c: &mut Criterion) {
    if !selected("critical_delays") {
        return;
    }
    let system = dip_closed_loop();
    let crossings = critical_delays(&system, 1.0).expect("critical delays");
    println!(
        "[critical_delays] DIP closed loop (2 DOF, rank-one K_d, so the exact rank-one method), tau <= 1: {} crossings",
        crossings.len()
    );
    for x in crossings.iter().take(8) {
        println!("    tau = {:.6}, omega = {:.6}, {:?}", x.tau, x.omega, x.direction);
    }
    let mut group = c.benchmark_group("critical_delays");
    group.sample_size(20).measurement_time(Duration::from_secs(3));
    group.bench_function("dip_tau_max_1", |b| {
        b.iter(|| critical_delays(black_box(&system), 1.0).expect("critical delays"));
    });
    group.finish();
}

/// 6. The unstable-root count of one mode: one stability-chart grid point.
fn mode_roots(c: &mut Criterion) {
    if !selected("mode_unstable_roots") {
        return;
    }
    let mode = ModalEquation { mass: 1.0, damping: 0.0, stiffness: -23.7834, kp: -200.0, kdp: 80.0, tau: 0.1 };
    let options = SpectrumOptions::default();
    let spectrum = mode.unstable_roots(&options).expect("spectrum");
    println!(
        "[mode_unstable_roots] m = 1, k = -23.7834, kp = -200, kdp = 80, tau = 0.1 (DDE dimension 2): \
         {} unstable roots, nodes {}, matrix_size {}, resolved {}; Lemma 1 says stable = {:?}",
        spectrum.unstable_count(),
        spectrum.nodes,
        spectrum.matrix_size,
        spectrum.resolved,
        mode.lemma1_stable(),
    );
    let mut group = c.benchmark_group("mode_unstable_roots");
    group.sample_size(20).measurement_time(Duration::from_secs(3));
    group.bench_function("one_grid_point", |b| {
        b.iter(|| black_box(&mode).unstable_roots(&options).expect("spectrum"));
    });
    group.finish();
}

/// Group 7, the noise benchmark's prediction: the DIP under the paper's PDP
/// design (Eq. 64 gains, tau = 0.14 s) at 1 kHz, sensor noise of power 1e-9.
fn noise_prediction(c: &mut Criterion) {
    if !selected("noise_covariance") {
        return;
    }
    // Eq. (55) as printed, under u = -(Kp + Kdp) q + Kdp q(t - tau) (Eq. 28).
    let plant = models::LinearPlant {
        mass: DMatrix::identity(2, 2),
        damping: DMatrix::zeros(2, 2),
        stiffness: k_tilde(),
        input: b_tilde(),
    };
    let (kp, kdp) = (nalgebra::dmatrix![41.0562, -32.4579], nalgebra::dmatrix![13.4, -22.5]);
    let feedback = Feedback::pdp(&(&kp + &kdp), &(-kdp), 0.14);
    let noise = SensorNoise { position_power: 1e-9, velocity_power: 1e-9, sample_time_s: 1e-3 };
    let rms = covariance(&plant, &feedback, &noise, 0.5e-3).expect("a stable loop").position_rms();
    println!("[noise_covariance] DIP (Eq. 55), PDP (paper), 1 kHz, P = 1e-9: theta rms {rms:?}");
    let mut group = c.benchmark_group("noise_covariance");
    group.sample_size(20).measurement_time(Duration::from_secs(5));
    group.bench_function("dip_pdp_paper_1khz", |b| {
        b.iter(|| covariance(black_box(&plant), &feedback, &noise, 0.5e-3).expect("a stable loop"));
    });
    group.finish();
}

criterion_group!(
    benches,
    fig6_sweep,
    chain50_spectrum,
    riccati,
    lyapunov_bench,
    critical,
    mode_roots,
    noise_prediction
);
criterion_main!(benches);
