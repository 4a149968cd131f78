//! Padé roots against python-control's `pade` and reference oracle O11
//! (`shared/reference/delay-systems-methods-and-oracles.md`).

use designer::closed_loop::DelayedSecondOrder;
use designer::pade::{PadeError, pade_coefficients, pade_roots};
use designer::spectrum::C64;
use nalgebra::DMatrix;

/// O11: the PDP mode q'' + 6 q - 3 q(t - 0.8) = 0 (w0^2 = 1, kp = 2, kdp = 3).
fn o11_mode() -> DelayedSecondOrder {
    let one = |v: f64| DMatrix::from_element(1, 1, v);
    DelayedSecondOrder {
        mass: one(1.0),
        damping: one(0.0),
        stiffness: one(6.0),
        delayed_stiffness: one(-3.0),
        tau: 0.8,
    }
}

const O11_ROOT: C64 = C64::new(-0.43115460954489, 3.07985615162920);

#[test]
fn coefficients_match_python_control_pade_1_3() {
    // control.pade(1, 3): num [-1, 12, -60, 120], den [1, 12, 60, 120], descending.
    let (p, q) = pade_coefficients(3);
    let scale = 120.0;
    let num: Vec<f64> = p.iter().rev().map(|c| c * scale).collect();
    let den: Vec<f64> = q.iter().rev().map(|c| c * scale).collect();
    println!("num {num:?} (python-control [-1, 12, -60, 120])");
    println!("den {den:?} (python-control [1, 12, 60, 120])");
    for (got, want) in num.iter().zip([-1.0, 12.0, -60.0, 120.0]).chain(den.iter().zip([1.0, 12.0, 60.0, 120.0])) {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
}

#[test]
fn coefficients_match_the_exponential_to_order_2m() {
    // e^{-x} - P(x)/Q(x) = -(-1)^m (m!)^2 / ((2m)! (2m+1)!) x^{2m+1} + O(x^{2m+2}).
    for m in 0..=8 {
        let (p, q) = pade_coefficients(m);
        assert_eq!((p.len(), q.len()), (m + 1, m + 1));
        let x: f64 = 0.1;
        let eval = |c: &[f64]| c.iter().rev().fold(0.0, |acc, ck| acc * x + ck);
        let err = ((-x).exp() - eval(&p) / eval(&q)).abs();
        let factorial = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
        let lead = factorial(m).powi(2) / (factorial(2 * m) * factorial(2 * m + 1)) * x.powi(2 * m as i32 + 1);
        println!("m = {m}: |e^-x - P/Q| at x = {x}: {err:.3e}, leading term {lead:.3e}");
        assert!(err <= 1.2 * lead + 4e-16, "m = {m}: {err:e} vs {lead:e}");
        if lead > 1e-12 {
            assert!(err >= 0.85 * lead, "m = {m}: {err:e} vs {lead:e}");
        }
        for (k, (pk, qk)) in p.iter().zip(&q).enumerate() {
            assert_eq!(*pk, if k % 2 == 0 { *qk } else { -qk }, "Q(x) = P(-x)");
        }
    }
}

#[test]
fn o11_rightmost_root_error_follows_the_table() {
    let table = [5.5e-1, 7.0e-2, 3.6e-3, 9.6e-5, 1.6e-6, 1.7e-8, 1.4e-10, 8.5e-13];
    let system = o11_mode();
    println!(" m   error       O11 table   rightmost Padé root");
    for (i, want) in table.iter().enumerate() {
        let m = i + 1;
        let roots = pade_roots(&system, m).expect("Padé roots");
        assert_eq!(roots.len(), m + 2, "degree m + 2");
        let rightmost = roots[0];
        let err = (rightmost - O11_ROOT).norm();
        println!("{m:2}   {err:.2e}    {want:.1e}     {rightmost:.14}");
        assert!(err <= 2.0 * want && err >= want / 2.0, "m = {m}: error {err:e}, table {want:e}");
    }
}

#[test]
fn pade_roots_seed_newton_on_the_exact_delta() {
    let system = o11_mode();
    let dde = system.to_dde().expect("dde");
    for m in 1..=8 {
        let seed = pade_roots(&system, m).expect("Padé roots")[0];
        let mut s = seed;
        for _ in 0..50 {
            let (delta, slope) = dde.characteristic(s);
            let Some(x) = delta.lu().solve(&slope) else { break };
            let step = x.trace().inv();
            s -= step;
            if step.norm() < 1e-14 * (1.0 + s.norm()) {
                break;
            }
        }
        let err = (s - O11_ROOT).norm();
        println!("m = {m}: seed {seed:.10} -> {s:.14}, error {err:.1e}");
        assert!(err < 1e-12, "m = {m}: Newton from the Padé seed ended at {s}");
    }
}

#[test]
fn padé_roots_are_roots_of_the_approximate_problem_and_exact_without_delay() {
    // Residual: (s^2 + 6) Q(0.8 s) - 3 P(0.8 s) = 0 at every root.
    let system = o11_mode();
    for m in [2, 5, 8] {
        let (p, q) = pade_coefficients(m);
        let eval = |c: &[f64], x: C64| c.iter().rev().fold(C64::new(0.0, 0.0), |acc, ck| acc * x + ck);
        for s in pade_roots(&system, m).expect("roots") {
            let x = s * 0.8;
            let r = (s * s + 6.0) * eval(&q, x) - eval(&p, x) * 3.0;
            let scale = (s.norm_sqr() + 6.0) * eval(&q, x).norm() + 3.0 * eval(&p, x).norm();
            assert!(r.norm() <= 1e-12 * scale, "m = {m}, s = {s}: residual {r}");
        }
    }
    // tau = 0: s^2 + 3 = 0 exactly, whatever the order.
    let ode = DelayedSecondOrder { tau: 0.0, ..o11_mode() };
    let roots = pade_roots(&ode, 6).expect("roots");
    assert_eq!(roots.len(), 2);
    assert!((roots[0] - C64::new(0.0, 3f64.sqrt())).norm() < 1e-14, "{roots:?}");
}

#[test]
fn matrix_case_and_errors() {
    // A 2-DOF system with rank-one K_d (the paper's single-input structure):
    // the zeros of Q(s tau) are roots of the polynomial problem too.
    let system = DelayedSecondOrder {
        mass: DMatrix::identity(2, 2),
        damping: DMatrix::zeros(2, 2),
        stiffness: DMatrix::from_row_slice(2, 2, &[5.0, 1.0, 1.0, 3.0]),
        delayed_stiffness: DMatrix::from_row_slice(2, 2, &[-1.0, -0.5, 0.0, 0.0]),
        tau: 0.5,
    };
    let m = 4;
    let roots = pade_roots(&system, m).expect("roots");
    assert_eq!(roots.len(), 2 * (m + 2));
    let (_, q) = pade_coefficients(m);
    let eval = |c: &[f64], x: C64| c.iter().rev().fold(C64::new(0.0, 0.0), |acc, ck| acc * x + ck);
    let spurious = roots.iter().filter(|s| eval(&q, **s * 0.5).norm() < 1e-8).count();
    println!("{spurious} of {} roots are zeros of Q(s tau)", roots.len());
    assert_eq!(spurious, m);
    let singular = DelayedSecondOrder { mass: DMatrix::zeros(2, 2), ..system.clone() };
    assert_eq!(pade_roots(&singular, 3), Err(PadeError::SingularMass));
    let bad = DelayedSecondOrder { tau: f64::NAN, ..system };
    assert_eq!(pade_roots(&bad, 3), Err(PadeError::BadInput));
}
