//! The retry policy for eigenvalue solves that do not converge lives in the
//! spectrum engine, once ([`designer::spectrum::RETRIES`]): with the first
//! solves of every spectrum made to fail
//! ([`SpectrumOptions::injected_failures`], as a QR or Krylov iteration that
//! stalls would), the computations behind `pdp-design under`, `fully`,
//! `roots` and `under --optimize` give what they give without failures;
//! beyond the retries the engine says so.

use std::path::Path;

use designer::closed_loop::{DelayedSecondOrder, gain_matrix};
use designer::fully::{ModalGains, design_fully};
use designer::spectrum::{RETRIES, SpectrumError, SpectrumOptions, rightmost};
use designer::under::design::{TauChoice, design_under};
use designer::under::optimize::optimize;
use models::LinearPlant;
use nalgebra::DMatrix;

fn linear(name: &str) -> LinearPlant {
    let path = format!(
        "{}/../plants/{name}",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    );
    let file = wire::PlantFile::load(Path::new(&path)).expect("plant file");
    models::Plant::try_from_file(&file).expect("plant").linearize()
}

fn failing(failures: usize) -> SpectrumOptions {
    SpectrumOptions { injected_failures: failures, ..SpectrumOptions::default() }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-10 * (1.0 + a.abs())
}

#[test]
fn under_with_the_best_delay_goes_through_the_retries() {
    // `pdp-design under --tau auto`: critical delays, stable intervals, the
    // sweep of the best delay and its checks, the final spectrum.
    let plant = linear("dip-cart.toml");
    let (q, r) = (DMatrix::identity(4, 4), DMatrix::identity(1, 1));
    let design = |options: &SpectrumOptions| {
        design_under(&plant, &q, &r, &[13.4, -22.5], TauChoice::Best, 1.0, options).expect("design")
    };
    let (clean, retried) = (design(&SpectrumOptions::default()), design(&failing(RETRIES)));
    println!("tau {} / {}, abscissa {} / {}", clean.tau, retried.tau, clean.abscissa, retried.abscissa);
    assert!(close(clean.tau, retried.tau) && close(clean.abscissa, retried.abscissa));
    assert_eq!(clean.stable_intervals, retried.stable_intervals);
}

#[test]
fn fully_goes_through_the_retries() {
    let plant = linear("manipulator.toml");
    let gains = ModalGains::Given { kp: vec![-200.0, -240.0], kdp: vec![80.0, 100.0] };
    let design = |options: &SpectrumOptions| design_fully(&plant, 0.1, &gains, options).expect("design");
    let (clean, retried) = (design(&SpectrumOptions::default()), design(&failing(RETRIES)));
    println!("abscissa {} / {}", clean.abscissa, retried.abscissa);
    assert!(close(clean.abscissa, retried.abscissa));
    assert!(clean.modes.iter().zip(&retried.modes).all(|(a, b)| close(a.abscissa, b.abscissa)));
}

#[test]
fn roots_of_a_controller_file_go_through_the_retries() {
    // What `pdp-design roots --window 5` computes for the paper's controller file.
    let path = format!(
        "{}/../controllers/dip-cart-pdp-paper.toml",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    );
    let file = wire::ControllerFile::load(Path::new(&path)).expect("controller file");
    let pdp = file.pdp.expect("a pdp law");
    let system = DelayedSecondOrder::pdp(
        &linear("dip-cart.toml"),
        &gain_matrix(&pdp.position_gain),
        &gain_matrix(&pdp.delayed_gain),
        pdp.tau_s,
    );
    let spectrum = |options: &SpectrumOptions| rightmost(&system, 5.0, options).expect("spectrum");
    let (clean, retried) = (spectrum(&SpectrumOptions::default()), spectrum(&failing(RETRIES)));
    assert_eq!(clean.roots.len(), retried.roots.len());
    assert!(clean.roots.iter().zip(&retried.roots).all(|(a, b)| (a.s - b.s).norm() <= 1e-10 * (1.0 + a.s.norm())));
    // One failure more than the policy retries: said, not hidden.
    assert!(matches!(rightmost(&system, 5.0, &failing(RETRIES + 1)), Err(SpectrumError::NoConvergence(_))));
}

#[test]
fn optimize_goes_through_the_retries_and_counts_what_still_fails() {
    let plant = linear("dip-cart.toml");
    let (q, r) = (DMatrix::identity(4, 4), DMatrix::identity(1, 1));
    let start = design_under(&plant, &q, &r, &[13.4, -22.5], TauChoice::Given(0.14), 1.0, &SpectrumOptions::default())
        .expect("design");
    let run = |options: &SpectrumOptions| {
        optimize(&plant, &start.step1.kp, &start.sensitivity, &start.kdp, start.tau, 1.0, Some(1000.0), options)
    };
    let (clean, retried) = (run(&SpectrumOptions::default()), run(&failing(RETRIES)));
    println!("abscissa {} / {}; failures {} / {}", clean.abscissa, retried.abscissa, clean.failures, retried.failures);
    assert_eq!((clean.failures, retried.failures), (0, 0));
    assert!(close(clean.abscissa, retried.abscissa) && close(clean.tau, retried.tau));
    // Every spectrum failing beyond the retries: each one is counted.
    let broken = run(&failing(RETRIES + 1));
    assert!(broken.evaluations > 0 && broken.failures == broken.evaluations);
}
