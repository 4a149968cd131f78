//! The paper's Fig. 3 as a test (Liu & Hu 2008, §4.1): the nonlinear two-link
//! manipulator of Eqs. (45)-(46) under the PDP feedback of Eq. (52),
//! `u(t) = Kp θ(t) + Kdp θ(t − 0.1)`, with the gains of Eq. (53), sampled at
//! 1 kHz with the delay made by a circular buffer of exactly N = 100 samples
//! (the paper's own suggestion at the end of §4.1: "the time delay is N times
//! of sample period where N is the length of the buffer").
//!
//! Each tick k (dt = 1 ms): measure θ_k, read θ_{k−100} from the buffer and
//! overwrite it with θ_k, compute u_k, integrate one RK4 step with u_k held
//! (zero-order hold). The history before t = 0 is constant, θ(t) = θ(0).

use std::error::Error;
use std::path::Path;

use models::{Plant, Rk4};
use plot::{Figure, LineStyle, series_color};

/// Sample period, s (1 kHz).
const DT_S: f64 = 1e-3;
/// The delay of Eq. (52), in samples: 0.1 s at 1 kHz.
const DELAY_TAPS: usize = 100;
/// Simulated time, s (Fig. 3's horizon).
const T_END_S: f64 = 5.0;
/// Initial angles, rad.
const THETA0: [f64; 2] = [0.1, -0.1];

/// Eq. (53): position gain (of the three-times-scaled torque, as `models` uses).
const KP: [[f64; 2]; 2] = [[-8.1821, -3.4168], [-3.4168, -6.8776]];
/// Eq. (53): delayed position gain.
const KDP: [[f64; 2]; 2] = [[3.3418, 1.3399], [1.3399, 2.7615]];
/// Gains off.
const ZERO: [[f64; 2]; 2] = [[0.0; 2]; 2];

/// A digital delay line of `N` samples (the circular buffer of §4.1): each
/// call reads the sample stored `N` calls ago and overwrites it with the
/// current one, so the delay is exactly `N` sample periods.
struct DelayLine {
    /// The last `N` samples; `buf[head]` is the oldest.
    buf: Vec<[f64; 2]>,
    /// Where the oldest sample is (and the current one goes).
    head: usize,
}

impl DelayLine {
    /// A line of `taps` samples holding a constant history `initial`.
    fn filled(taps: usize, initial: [f64; 2]) -> Self {
        assert!(taps > 0, "a delay line needs at least one tap");
        Self { buf: vec![initial; taps], head: 0 }
    }

    /// Stores `current` and returns the sample from `taps` calls ago.
    fn shift(&mut self, current: [f64; 2]) -> [f64; 2] {
        let delayed = std::mem::replace(&mut self.buf[self.head], current);
        self.head = (self.head + 1) % self.buf.len();
        delayed
    }
}

/// Eq. (52): `u = Kp θ(t) + Kdp θ(t − τ)`, for the current `x` and delayed `y`.
fn pdp(kp: &[[f64; 2]; 2], kdp: &[[f64; 2]; 2], x: [f64; 2], y: [f64; 2]) -> [f64; 2] {
    let row = |i: usize| kp[i][0] * x[0] + kp[i][1] * x[1] + kdp[i][0] * y[0] + kdp[i][1] * y[1];
    [row(0), row(1)]
}

/// The manipulator of `plants/manipulator.toml` (Table 1).
fn manipulator() -> Result<Plant, Box<dyn Error>> {
    let path = format!(
        "{}/../plants/manipulator.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    );
    let file = wire::PlantFile::load(Path::new(&path))?;
    Ok(Plant::try_from_file(&file)?)
}

/// θ at every tick t = k dt, k = 0..=T_END_S/dt, under Eq. (52) with a
/// delay line of `taps` samples. Stops early (returning the shorter
/// trajectory) once |θ| exceeds 2π, where the arm has long fallen.
fn simulate(plant: &Plant, kp: &[[f64; 2]; 2], kdp: &[[f64; 2]; 2], taps: usize) -> Vec<[f64; 2]> {
    let ticks = (T_END_S / DT_S).round() as usize;
    let (mut q, mut qd) = (THETA0, [0.0; 2]);
    let mut line = DelayLine::filled(taps, THETA0);
    let mut rk4 = Rk4::new(plant.dof());
    let mut trajectory = Vec::with_capacity(ticks + 1);
    for _ in 0..ticks {
        trajectory.push(q);
        if max_abs(q) > std::f64::consts::TAU {
            return trajectory;
        }
        let delayed = line.shift(q);
        let u = pdp(kp, kdp, q, delayed);
        rk4.step(plant, &mut q, &mut qd, &u, DT_S);
    }
    trajectory.push(q);
    trajectory
}

/// max(|θ1|, |θ2|).
fn max_abs(theta: [f64; 2]) -> f64 {
    theta[0].abs().max(theta[1].abs())
}

/// Fig. 3 redrawn: θ1 and θ2 against time.
fn fig3(trajectory: &[[f64; 2]]) -> Figure {
    let mut fig = Figure::new(
        "Fig. 3: manipulator under PDP feedback, Eq. (53), τ = 0.1 s",
        "t (s)",
        "θ (rad)",
        (0.0, T_END_S),
        (-0.12, 0.12),
    );
    for (i, name) in ["θ1", "θ2"].iter().enumerate() {
        let points: Vec<(f64, f64)> = trajectory.iter().enumerate().map(|(k, q)| (k as f64 * DT_S, q[i])).collect();
        let style = LineStyle { color: series_color(i), width_px: 2.0, dashed: i == 1 };
        fig.line(&points, &style, Some(name));
    }
    fig
}

#[test]
fn delay_line_delays_by_exactly_n_samples() {
    let mut line = DelayLine::filled(3, [-1.0, -2.0]);
    let out: Vec<f64> = (0..8).map(|k| line.shift([k as f64, 0.0])[0]).collect();
    // Constant history for the first N ticks, then the sample of tick k − N.
    assert_eq!(out, [-1.0, -1.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0]);
}

#[test]
fn fig3_pdp_stabilizes_manipulator() -> Result<(), Box<dyn Error>> {
    let plant = manipulator()?;
    let trajectory = simulate(&plant, &KP, &KDP, DELAY_TAPS);
    let ticks = (T_END_S / DT_S).round() as usize;
    assert_eq!(trajectory.len(), ticks + 1, "simulation stopped early");
    let peak = trajectory.iter().copied().map(max_abs).fold(0.0, f64::max);
    let last = trajectory[ticks];
    println!(
        "Fig. 3, t = {T_END_S} s: theta1 = {:+.3e} rad, theta2 = {:+.3e} rad \
         (paper: both settled at 0); peak |theta| = {peak:.4} rad",
        last[0], last[1]
    );
    assert!(peak < 0.5, "|theta| reached {peak} rad");
    assert!(max_abs(last) < 1e-3, "theta(5 s) = {last:?}");
    if let Some(dir) = std::env::var_os("DESIGNER_PLOT_SAMPLES") {
        std::fs::write(Path::new(&dir).join("fig3.svg"), fig3(&trajectory).to_svg())?;
    }
    Ok(())
}

#[test]
fn fig3_without_gains_the_arm_falls() -> Result<(), Box<dyn Error>> {
    let plant = manipulator()?;
    let trajectory = simulate(&plant, &ZERO, &ZERO, DELAY_TAPS);
    let fall = trajectory.iter().position(|&q| max_abs(q) > 1.0);
    match fall {
        Some(k) => println!("gains off: |theta| > 1 rad at t = {:.3} s", k as f64 * DT_S),
        None => panic!("gains off: |theta| stayed below 1 rad for {T_END_S} s"),
    }
    Ok(())
}

/// A buffer of N + 1 samples delays by 0.101 s: the test must see the
/// difference, or it could not catch an off-by-one in a delay line.
#[test]
fn fig3_one_extra_tap_is_detectable() -> Result<(), Box<dyn Error>> {
    let plant = manipulator()?;
    let exact = simulate(&plant, &KP, &KDP, DELAY_TAPS);
    let longer = simulate(&plant, &KP, &KDP, DELAY_TAPS + 1);
    assert_eq!(exact.len(), longer.len());
    let (at, gap) = exact
        .iter()
        .zip(&longer)
        .map(|(a, b)| max_abs([a[0] - b[0], a[1] - b[1]]))
        .enumerate()
        .fold((0, 0.0), |best, (k, d)| if d > best.1 { (k, d) } else { best });
    // The two agree for the first N ticks (constant history either way) ...
    assert!(exact[..=DELAY_TAPS].iter().zip(&longer).all(|(a, b)| a == b));
    // ... then part measurably: 0.5 % of θ(0), eight orders of magnitude
    // above RK4's error at this step (O(dt⁵) ≈ 1e-15 per step).
    println!(
        "N = {DELAY_TAPS} vs N = {} taps: max |delta theta| = {gap:.3e} rad at t = {:.3} s",
        DELAY_TAPS + 1,
        at as f64 * DT_S
    );
    assert!(gap > 1e-4, "an extra tap changed theta by only {gap:.3e} rad");
    Ok(())
}
