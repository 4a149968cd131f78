use super::*;
use crate::{FilteredDerivative, KalmanFilter, LqrLaw};

fn pdp(tau_s: f64) -> ControllerFile {
    let text = format!(
        "plant = \"x\"\ndof = 1\ninputs = 1\n[pdp]\ntau_s = {tau_s:?}\nposition_gain = [[2.0]]\ndelayed_gain = [[10.0]]\n"
    );
    ControllerFile::from_toml_str("c.toml", &text).expect("valid")
}

fn lqr(law: LqrLaw) -> ControllerFile {
    ControllerFile {
        plant: "x".into(),
        dof: 1,
        inputs: 1,
        note: String::new(),
        abscissa: None,
        pdp: None,
        lqr: Some(law),
    }
}

/// `u = -q'` (K = [0, 1]): the command is minus the velocity estimate.
fn velocity_law(law: LqrLaw) -> ControlLaw {
    ControlLaw::new(&lqr(law), 100.0, DelayRounding::Refuse).expect("law")
}

fn run(law: &mut ControlLaw, samples: &[(f64, f64)]) -> Vec<f64> {
    let mut u = [0.0];
    samples
        .iter()
        .map(|&(q, qd)| {
            law.command(&[q], &[qd], &mut u);
            u[0]
        })
        .collect()
}

/// An impulse in q reaches the delayed term after exactly N ticks.
#[test]
fn delay_line_has_exactly_n_taps() {
    let mut law = ControlLaw::new(&pdp(0.003), 1000.0, DelayRounding::Refuse).expect("law");
    assert_eq!(law.taps(), Some(3));
    let out = run(&mut law, &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0].map(|q| (q, 0.0)));
    // -2 q_k - 10 q_{k-3}: the impulse at k = 1 shows at k = 4.
    assert_eq!(out, vec![0.0, -2.0, 0.0, 0.0, -10.0, 0.0]);
}

#[test]
fn history_starts_constant_and_lost_ticks_hold_the_last_sample() {
    let mut law = ControlLaw::new(&pdp(0.002), 1000.0, DelayRounding::Refuse).expect("law");
    let mut u = [0.0];
    law.lost(3); // nothing to hold before the first sample
    law.command(&[1.0], &[0.0], &mut u);
    assert_eq!(u[0], -12.0); // history primed with q_0 = 1
    law.command(&[5.0], &[0.0], &mut u); // tick 1
    assert_eq!(u[0], -20.0);
    law.lost(1); // tick 2 lost: held at 5
    law.command(&[0.0], &[0.0], &mut u); // tick 3 reads tick 1
    assert_eq!(u[0], -50.0);
    law.command(&[0.0], &[0.0], &mut u); // tick 4 reads the held tick 2
    assert_eq!(u[0], -50.0);
    law.command(&[0.0], &[0.0], &mut u); // tick 5 reads tick 3
    assert_eq!(u[0], 0.0);
}

#[test]
fn fractional_delay_is_refused_unless_rounding() {
    let err = ControlLaw::new(&pdp(0.0025), 1000.0, DelayRounding::Refuse).expect_err("2.5 ticks");
    assert!(matches!(err, LawError::FractionalDelay { .. }), "{err}");
    let law = ControlLaw::new(&pdp(0.0026), 1000.0, DelayRounding::Nearest).expect("rounded");
    assert_eq!(law.taps(), Some(3));
}

/// A mistyped delay (a year, or 1e300 s) is refused before the delay
/// line is allocated; the longest allowed one is built.
#[test]
fn a_delay_line_beyond_max_taps_is_refused() {
    for tau in [3.15e7, 1e300] {
        for rounding in [DelayRounding::Refuse, DelayRounding::Nearest] {
            let err = ControlLaw::new(&pdp(tau), 1000.0, rounding).expect_err("too long");
            assert!(matches!(err, LawError::DelayTooLong { .. }), "{err}");
        }
    }
    let longest = ControlLaw::new(&pdp(MAX_TAPS as f64 / 1000.0), 1000.0, DelayRounding::Refuse).expect("law");
    assert_eq!(longest.taps(), Some(MAX_TAPS));
}

#[test]
fn lqr_reads_positions_and_velocities_and_saturates() {
    let mut law = velocity_law(LqrLaw::with_sensor(vec![vec![3.0, 4.0]]));
    assert!(law.uses_velocity() && law.taps().is_none());
    assert_eq!(run(&mut law, &[(1.0, 0.5)]), [-5.0]);
    let mut law = law.saturating(Some(2.0));
    assert_eq!(run(&mut law, &[(1.0, 0.5), (-1.0, -0.5)]), [-2.0, 2.0]);
}

/// `u = -q'` with differences over the ticks that passed: zero at first,
/// then the slope over one tick, then over a gap of two.
#[test]
fn differences_span_lost_ticks() {
    let mut law = velocity_law(LqrLaw::with_sensor(vec![vec![0.0, 1.0]])).differencing().expect("plain LQR");
    assert!(!law.uses_velocity());
    let mut out = run(&mut law, &[(1.0, 99.0), (1.5, 99.0)]);
    law.lost(1);
    out.extend(run(&mut law, &[(2.5, 99.0)]));
    assert_eq!(out, [-0.0, -50.0, -50.0]);
    let pdp_law = ControlLaw::new(&pdp(0.01), 100.0, DelayRounding::Refuse).expect("law");
    assert!(matches!(pdp_law.differencing(), Err(LawError::NotDifferentiable(_))));
}

/// The filtered derivative against its closed forms: a ramp of slope c
/// from rest gives `v_k = c (1 - a^k)`; a gap of e ticks on the ramp is the
/// same as e ticks of it (the exact response to a constant slope).
#[test]
fn filtered_derivative_follows_its_closed_form() {
    let (tau, h, c): (f64, f64, f64) = (0.03, 0.01, 2.0);
    let a: f64 = (-h / tau).exp();
    let filtered = || {
        let law = LqrLaw {
            filtered_derivative: Some(FilteredDerivative { time_constant_s: tau }),
            ..LqrLaw::with_sensor(vec![vec![0.0, 1.0]])
        };
        velocity_law(law)
    };
    let mut law = filtered();
    let ramp: Vec<(f64, f64)> = (0..6).map(|k| (c * h * k as f64, 99.0)).collect();
    let v = run(&mut law, &ramp);
    for (k, vk) in v.iter().enumerate() {
        let exact = c * (1.0 - a.powi(k as i32));
        assert!((-vk - exact).abs() < 1e-12, "k = {k}: {} vs {exact}", -vk);
    }
    let mut gapped = filtered();
    let mut w = run(&mut gapped, &ramp[..2]);
    gapped.lost(3);
    w.extend(run(&mut gapped, &ramp[5..6]));
    assert!((w[2] - v[5]).abs() < 1e-12, "{} vs {}", w[2], v[5]);
}

fn kalman_law() -> ControlLaw {
    // x = [q; q'] of q'' = u at h = 0.01; K = [1, 2]; L = [0.5; 2].
    let law = LqrLaw {
        kalman: Some(KalmanFilter {
            rate_hz: 100.0,
            transition: vec![vec![1.0, 0.01], vec![0.0, 1.0]],
            input: vec![vec![5e-5], vec![0.01]],
            gain: vec![vec![0.5], vec![2.0]],
            position_noise_power: None,
            process_noise_power: None,
        }),
        ..LqrLaw::with_sensor(vec![vec![1.0, 2.0]])
    };
    velocity_law(law)
}

/// One predict and update by hand, and a lost tick as one more prediction.
#[test]
fn kalman_filter_predicts_with_the_command_it_sent_and_corrects() {
    let mut law = kalman_law();
    assert!(!law.uses_velocity());
    let mut u = [0.0];
    law.command(&[0.2], &[99.0], &mut u); // x̂_0 = [0.2, 0]
    assert_eq!(u[0], -0.2);
    // x̄ = [0.2, 0 - 0.2 * 0.01] + [0.2 * 5e-5 ... ]: Φ x̂ + Γ u.
    let xbar = [0.2 + 5e-5 * -0.2, 0.01 * -0.2];
    let innovation = 0.3 - xbar[0];
    let xhat = [xbar[0] + 0.5 * innovation, xbar[1] + 2.0 * innovation];
    law.command(&[0.3], &[99.0], &mut u);
    let want = -(xhat[0] + 2.0 * xhat[1]);
    assert!((u[0] - want).abs() < 1e-15, "{} vs {want}", u[0]);
    // A lost tick: one prediction with the same command, then the update.
    let mut twice = kalman_law();
    let mut v = [0.0];
    twice.command(&[0.2], &[0.0], &mut v);
    twice.lost(1);
    twice.command(&[0.3], &[0.0], &mut v);
    let x2 = [xbar[0] + 0.01 * xbar[1] + 5e-5 * -0.2, xbar[1] + 0.01 * -0.2];
    let innovation = 0.3 - x2[0];
    let want = -((x2[0] + 0.5 * innovation) + 2.0 * (x2[1] + 2.0 * innovation));
    assert!((v[0] - want).abs() < 1e-15, "{} vs {want}", v[0]);
}

#[test]
fn a_kalman_filter_runs_only_at_its_design_rate() {
    let file = lqr(LqrLaw {
        kalman: Some(KalmanFilter {
            rate_hz: 1000.0,
            transition: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
            input: vec![vec![0.0], vec![0.0]],
            gain: vec![vec![0.0], vec![0.0]],
            position_noise_power: None,
            process_noise_power: None,
        }),
        ..LqrLaw::with_sensor(vec![vec![1.0, 2.0]])
    });
    let err = ControlLaw::new(&file, 500.0, DelayRounding::Refuse).expect_err("wrong rate");
    assert_eq!(err, LawError::RateMismatch { designed_hz: 1000.0, rate_hz: 500.0 });
    assert!(err.to_string().contains("designed for 1000 Hz, not 500 Hz"), "{err}");
}
