//! Criterion benchmarks of the designer's numerics (Liu & Hu 2008).
//!
//! Groups (run one with `cargo bench -p designer --bench designer -- <group>`):
//!
//! * `fig6_sweep`: [`tau_sweep`] over 301 delays in `[0, 0.3]` on the paper's
//!   double inverted pendulum (DIP) closed loop, §4.2, Fig. 6: the certified
//!   continuation (`new`) and, in the same run, the sweep before issue 15
//!   (`before`: periodic checks by [`Engine::Baseline`]).
//! * `chain_spectrum`: one [`rightmost`] call (window 0.1) on chains of 10,
//!   25, 50, 100 and 200 unit masses and springs with one delayed input (DDE
//!   dimension 2n), by the engine (criterion medians) and, once each for the
//!   chains of up to 50 masses, by [`Engine::Baseline`] (minutes per call
//!   at 50: timed once, not looped); the growth exponent of the engine's
//!   time against n, and the 50-mass chain's roots against a dense solve.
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
use designer::spectrum::{Engine, Spectrum, SpectrumOptions, rightmost};
use designer::sweep::{Certification, SweepOptions, tau_sweep};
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

/// Degrees of freedom of the chains.
const CHAIN_DOFS: [usize; 5] = [10, 25, 50, 100, 200];
/// Chains the baseline engine is timed on (once each: the 50-mass chain takes
/// about a minute per call, the larger ones would take hours).
const BASELINE_DOFS: [usize; 3] = [10, 25, 50];
/// Delay of the chains' PDP loops, s.
const CHAIN_TAU: f64 = 0.5;
/// Gains of the chains' PDP law `u = -P q - D q(t - τ)` (on mass 1 only).
const CHAIN_P: f64 = 0.5;
const CHAIN_D: f64 = -0.3;

/// `n` unit masses, unit springs, both ends fixed to walls (so K is the full
/// tridiagonal `[-1, 2, -1]`, positive definite: the open loop has n
/// undamped modes with frequencies `2 sin(j π / (2 (n + 1)))`), force on mass
/// 1, PDP law `u = -P q - D q(t - τ)` with `P = 0.5 e1ᵀ`, `D = -0.3 e1ᵀ`,
/// τ = 0.5: `q'' + (K + B P) q + B D q(t - τ) = 0`. `D < 0` because for
/// slow modes `-D q(t - τ) ≈ -D q + D τ q'`: the delayed term damps only
/// when `D < 0`; here the net static gain is `P + D = 0.2` and every mode is
/// damped, if barely (for n = 50 the abscissa is about -8e-6, and all 100
/// roots lie within a window of 0.1).
fn chain_closed_loop(n: usize) -> DelayedSecondOrder {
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
    ["fig6_sweep", "chain_spectrum", "care", "lyap", "critical_delays", "mode_unstable_roots", "noise_covariance"];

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

/// The sweep before issue 15: a check by the baseline engine every 10
/// points and where continuation looks unreliable.
fn sweep_before() -> SweepOptions {
    SweepOptions {
        certification: Certification::Periodic(10),
        spectrum: SpectrumOptions { engine: Engine::Baseline, ..SpectrumOptions::default() },
        ..SweepOptions::default()
    }
}

/// 1. Fig. 6: the spectral abscissa over 301 delays in `[0, 0.3]`, now and before.
fn fig6_sweep(c: &mut Criterion) {
    if !selected("fig6_sweep") {
        return;
    }
    let system = dip_closed_loop();
    let taus: Vec<f64> = (0..=300).map(|i| 0.3 * i as f64 / 300.0).collect();
    let (options, before) = (SweepOptions::default(), sweep_before());
    let dde = system.to_dde().expect("dde");
    let start = Instant::now();
    let sweep = tau_sweep(&system, &taus, &options).expect("sweep");
    let once = start.elapsed();
    let start = Instant::now();
    let old = tau_sweep(&system, &taus, &before).expect("sweep before");
    let once_before = start.elapsed();
    let best = sweep.points.iter().min_by(|a, b| a.abscissa.total_cmp(&b.abscissa)).expect("points");
    let difference =
        sweep.points.iter().zip(&old.points).map(|(a, b)| (a.abscissa - b.abscissa).abs()).fold(0.0, f64::max);
    let check = rightmost(&system, options.window, &options.spectrum).expect("spectrum at 0.14");
    println!(
        "[fig6_sweep] DIP: 2 DOF, DDE dimension {}, {} delays in [0, 0.3]; min alpha = {:.6} at tau = {:.3}, \
         zero crossing at {:?}\n    now: {} collocation spectra, {} corrections, one sweep {once:.3?} (a spectrum \
         at tau = 0.14: N = {}, matrix {}x{})\n    before: {} spectra, {} corrections, one sweep {once_before:.3?}; \
         largest difference of the two sweeps {difference:.1e}",
        dde.dim(),
        sweep.points.len(),
        best.abscissa,
        best.tau,
        sweep.zero_crossings,
        sweep.global_checks,
        sweep.corrections,
        check.nodes,
        check.matrix_size,
        check.matrix_size,
        old.global_checks,
        old.corrections,
    );
    let mut group = c.benchmark_group("fig6_sweep");
    group.sample_size(10).measurement_time(Duration::from_secs(10)).sampling_mode(SamplingMode::Flat);
    group.bench_function("tau_sweep_301/new", |b| {
        b.iter(|| tau_sweep(black_box(&system), black_box(&taus), &options).expect("sweep"));
    });
    group.bench_function("tau_sweep_301/before", |b| {
        b.iter(|| tau_sweep(black_box(&system), black_box(&taus), &before).expect("sweep"));
    });
    group.finish();
}

fn count(spectrum: &Spectrum) -> usize {
    spectrum.roots.iter().map(|r| r.multiplicity).sum()
}

/// Group 2: one spectrum (window 0.1) of each chain, by the engine and, up to 50
/// masses and once, by the baseline engine; the growth exponent of the
/// time against n; the 50-mass chain's roots against a dense solve.
fn chain_spectrum(c: &mut Criterion) {
    if !selected("chain_spectrum") {
        return;
    }
    let window = 0.1;
    let options = SpectrumOptions::default();
    let mut group = c.benchmark_group("chain_spectrum");
    group.sample_size(10).sampling_mode(SamplingMode::Flat);
    let mut times: Vec<(usize, f64)> = Vec::new();
    for n in CHAIN_DOFS {
        let system = chain_closed_loop(n);
        let start = Instant::now();
        let spectrum = rightmost(&system, window, &options).expect("spectrum");
        let once = start.elapsed();
        times.push((n, once.as_secs_f64()));
        println!(
            "[chain_spectrum/{n}] {n} masses (DDE dimension {}): {} roots, abscissa {:.6e}, N = {}, operator {}, \
             resolved {}; one call {once:.3?}",
            2 * n,
            count(&spectrum),
            spectrum.abscissa(),
            spectrum.nodes,
            spectrum.matrix_size,
            spectrum.resolved,
        );
        if BASELINE_DOFS.contains(&n) {
            let baseline = SpectrumOptions { engine: Engine::Baseline, ..options };
            let start = Instant::now();
            let old = rightmost(&system, window, &baseline);
            let once_before = start.elapsed();
            match old {
                Ok(old) => {
                    let worst =
                        old.roots.iter().zip(&spectrum.roots).map(|(a, b)| (a.s - b.s).norm()).fold(0.0, f64::max);
                    println!(
                        "    baseline engine: {} roots, N = {}, one call {once_before:.3?} ({:.0} times the engine's); \
                         largest difference of the roots {worst:.1e}",
                        count(&old),
                        old.nodes,
                        once_before.as_secs_f64() / once.as_secs_f64(),
                    );
                }
                Err(e) => println!("    baseline engine FAILED after {once_before:.3?}: {e}"),
            }
        }
        if n == 50 {
            let dense = SpectrumOptions { engine: Engine::Dense, ..options };
            let start = Instant::now();
            let d = rightmost(&system, window, &dense).expect("dense");
            let worst = d.roots.iter().zip(&spectrum.roots).map(|(a, b)| (a.s - b.s).norm()).fold(0.0, f64::max);
            println!(
                "    dense eigensolve of the same collocation matrix ({0}x{0}): {1} roots in {2:.3?}; largest \
                 difference of the roots {worst:.1e}",
                d.matrix_size,
                count(&d),
                start.elapsed(),
            );
        }
        group.measurement_time(once.mul_f64(12.0).max(Duration::from_secs(3)));
        group.bench_function(format!("rightmost_w0.1/{n}"), |b| {
            b.iter(|| rightmost(black_box(&system), window, &options).expect("spectrum"));
        });
    }
    group.finish();
    // Least squares of ln t against ln n.
    let (xs, ys): (Vec<f64>, Vec<f64>) = times.iter().map(|(n, t)| ((*n as f64).ln(), t.ln())).unzip();
    let (mx, my) = (xs.iter().sum::<f64>() / xs.len() as f64, ys.iter().sum::<f64>() / ys.len() as f64);
    let slope = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum::<f64>()
        / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    println!("[chain_spectrum] growth of one call's time against n (single shots, 10 to 200 masses): n^{slope:.2}");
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

criterion_group!(benches, fig6_sweep, chain_spectrum, riccati, lyapunov_bench, critical, mode_roots, noise_prediction);
criterion_main!(benches);
