//! The noise benchmark's analytic prediction (designer::noise, the frequency
//! integral on the linearized loop) against the loop the processes run, in
//! process: at low noise the RMS the plant-proc statistics measure must
//! match it within the sampling error of the runs.
//!
//! Each run is 120 s with the RMS over its second half; the RMS of one such
//! window scatters by about 4% (the loops' correlation time is about 0.4
//! s), so the mean of 8 seeds (a standard error near 2%) is held to 10%.

use designer::noise::{Feedback, SensorNoise, covariance};
use stack_tests::reference::{Scenario, root, run};

const POWER: f64 = 1e-10;

fn predicted(controller: &str) -> Vec<f64> {
    let plant_file = wire::PlantFile::load(&root().join("plants/dip-cart.toml")).expect("plant file");
    let plant = models::Plant::from_file(&plant_file).linearize();
    let file = wire::ControllerFile::load(&root().join(controller)).expect("controller file");
    let noise = SensorNoise { position_power: POWER, velocity_power: POWER, sample_time_s: 1e-3 };
    let feedback = Feedback::of_controller(&file, None).expect("a law");
    covariance(&plant, &feedback, &noise, 0.5e-3).expect("a stable loop").position_rms()
}

fn measured(controller: &'static str) -> Vec<f64> {
    let seeds = [11, 12, 13, 14, 15, 16, 17, 18];
    let mut sums = vec![0.0; 2];
    for seed in seeds {
        let s = Scenario {
            plant: "plants/dip-cart.toml",
            controller,
            rate: 1000,
            duration: 120.0,
            initial: vec![0.0, 0.0],
            noise_power: POWER,
            seed,
            velocity_noise_power: POWER,
            velocity: controller_proc::Velocity::Sensor,
            fault_nan_from: None,
        };
        let (_, outcome) = run(&s);
        for (sum, c) in sums.iter_mut().zip(&outcome.coordinates) {
            *sum += c.rms / seeds.len() as f64;
        }
    }
    sums
}

fn check(controller: &'static str) {
    let (m, p) = (measured(controller), predicted(controller));
    println!("{controller}: measured {m:?}, predicted {p:?}");
    for (m, p) in m.iter().zip(&p) {
        assert!((m / p - 1.0).abs() < 0.1, "{controller}: measured {m:e}, predicted {p:e}");
    }
}

#[test]
fn pdp_rms_matches_the_prediction_at_low_noise() {
    check("controllers/dip-cart-pdp-paper.toml");
}

#[test]
fn lqr_rms_matches_the_prediction_at_low_noise() {
    check("controllers/dip-cart-lqr.toml");
}
