//! `pdp-design lqr`: the LQR baseline `u = -K_sf [q; q']` (Eq. 57), on the
//! sensor's state or, for a controller that sees positions only, on a
//! filtered derivative or a steady-state Kalman filter (LQG) at the tick
//! rate, tuned for the least predicted angle RMS.

use designer::care::lqr;
use designer::closed_loop::DelayedSecondOrder;
use designer::noise::{Covariance, SensorNoise};
use designer::position_only::{Conditions, tune_filter, tune_kalman};
use designer::sampled::{DigitalController, SampledLoop};
use designer::spectrum::{SpectrumOptions, rightmost};
use designer::under::step1::first_order_plant;
use serde::Serialize;
use wire::{ControllerFile, FilteredDerivative, KalmanFilter, LqrLaw};

use crate::args::{Format, LqrArgs};
use crate::error::CliError;
use crate::inputs::{load_plant, write_file};
use crate::loop_args::{EstimatorArg, Knob};
use crate::loops::loop_timing;
use crate::output::{informative, print_json, rows};
use crate::weights::weights;

#[derive(Serialize)]
struct Json {
    plant: String,
    state_gain: Vec<Vec<f64>>,
    closed_loop: Vec<(f64, f64)>,
    abscissa: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    estimator: Option<EstimatorJson>,
    controller_file: Option<String>,
}

/// A position-only estimator as designed.
#[derive(Serialize)]
struct EstimatorJson {
    kind: &'static str,
    rate_hz: f64,
    position_noise_power: f64,
    /// `filter_time_constant_s` or `process_noise_power`.
    knob: &'static str,
    value: f64,
    tuned: bool,
    /// The sampled loop's.
    spectral_radius: f64,
    decay_rate: f64,
    predicted_position_rms: Vec<f64>,
    predicted_input_rms: Vec<f64>,
}

pub fn run(args: &LqrArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    let (q, r) = weights(&args.weights, n, m)?;
    let (a, b) = first_order_plant(&loaded.linear)
        .ok_or_else(|| CliError::input(format!("{}: singular mass matrix", args.plant.display())))?;
    let care =
        lqr(&a, &b, &q, &r).map_err(|e| CliError::input(format!("{}: LQR (Eq. 57): {e}", args.plant.display())))?;
    let dde = DelayedSecondOrder::lqr(&loaded.linear, &care.gain).to_dde().map_err(CliError::failed)?;
    let abscissa = rightmost(&dde, 0.0, &SpectrumOptions::default())?.abscissa();
    let (law, estimator) = position_only(args, &loaded.linear, &care.gain)?;
    let note = match &estimator {
        None => "pdp-design lqr (Eq. 57, u = -K_sf [q; q'])".to_owned(),
        Some(e) => format!(
            "pdp-design lqr --estimator {} (Eq. 57's K_sf on the estimated state; {} = {:e}{}, designed for position noise power {:e} at {} Hz; abscissa: the sampled loop's decay rate)",
            e.kind,
            e.knob,
            e.value,
            if e.tuned { ", tuned" } else { "" },
            e.position_noise_power,
            e.rate_hz
        ),
    };
    if let Some(out) = &args.out {
        let c = ControllerFile {
            plant: loaded.file.name.clone(),
            dof: n,
            inputs: m,
            note,
            abscissa: Some(informative(estimator.as_ref().map_or(abscissa, |e| e.decay_rate))),
            pdp: None,
            lqr: Some(law),
        };
        write_file(out, &c.to_toml_string())?;
    }
    let json = Json {
        plant: loaded.file.name.clone(),
        state_gain: rows(&care.gain),
        closed_loop: care.closed_loop.iter().map(|s| (s.re, s.im)).collect(),
        abscissa,
        estimator,
        controller_file: args.out.as_ref().map(|p| p.display().to_string()),
    };
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            println!("LQR baseline for {} (Eq. 57): u = -K [q; q'], K = {:?}", json.plant, json.state_gain);
            println!("closed-loop eigenvalues: {:?}", json.closed_loop);
            println!("spectral abscissa {:.6} 1/s", json.abscissa);
            if let Some(e) = &json.estimator {
                println!(
                    "on a {} estimate of the state from the positions at {} Hz: {} = {:.6e}{}; sampled loop spectral radius {:.9} (decay rate {:.4} 1/s); predicted at position noise power {:e}: rms {:?}, u rms {:?}",
                    e.kind,
                    e.rate_hz,
                    e.knob,
                    e.value,
                    if e.tuned { " (the least predicted angle RMS)" } else { "" },
                    e.spectral_radius,
                    e.decay_rate,
                    e.position_noise_power,
                    e.predicted_position_rms,
                    e.predicted_input_rms
                );
            }
            if let Some(f) = &json.controller_file {
                println!("controller file written: {f}");
            }
            Ok(())
        }
    }
}

/// The law on the estimator `args` asks for, and what it was designed to.
fn position_only(
    args: &LqrArgs,
    plant: &models::LinearPlant,
    k: &nalgebra::DMatrix<f64>,
) -> Result<(LqrLaw, Option<EstimatorJson>), CliError> {
    let e = &args.estimator;
    let law = LqrLaw::with_sensor(rows(k));
    let misplaced = |flag: &str, kind: &str| CliError::input(format!("{flag}: only with --estimator {kind}"));
    if e.filter_time_constant.is_some() && e.estimator != EstimatorArg::Filtered {
        return Err(misplaced("--filter-time-constant", "filtered"));
    }
    if e.process_noise_power.is_some() && e.estimator != EstimatorArg::Kalman {
        return Err(misplaced("--process-noise-power", "kalman"));
    }
    let noise =
        SensorNoise { position_power: e.position_noise_power, velocity_power: 0.0, sample_time_s: 1.0 / e.rate };
    let at = Conditions { rate_hz: e.rate, noise, timing: loop_timing(&e.timing, 1.0 / e.rate)? };
    let fail =
        |what: &str, err: &dyn std::fmt::Display| CliError::input(format!("{}: {what}: {err}", args.plant.display()));
    let value = |knob: Option<Knob>| match knob {
        Some(Knob::Value(v)) => Some(v),
        Some(Knob::Auto) | None => None,
    };
    let (law, kind, knob, tuned, controller, covariance): (LqrLaw, _, _, _, DigitalController, Covariance) =
        match e.estimator {
            EstimatorArg::Sensor => return Ok((law, None)),
            EstimatorArg::Filtered => {
                let (t, covariance) = match value(e.filter_time_constant) {
                    Some(t) => (t, None),
                    None => {
                        let tuned = tune_filter(plant, k, &at).map_err(|err| fail("filtered derivative", &err))?;
                        (tuned.knob, Some(tuned.covariance))
                    }
                };
                let controller = DigitalController::lqr_filtered(k, 1.0 / e.rate, t);
                let covariance = match covariance {
                    Some(c) => c,
                    None => predict(plant, &controller, &at).map_err(|err| fail("filtered derivative", &err))?,
                };
                let law = LqrLaw { filtered_derivative: Some(FilteredDerivative { time_constant_s: t }), ..law };
                (
                    law,
                    "filtered",
                    ("filter_time_constant_s", t),
                    left_to_tuning(e.filter_time_constant),
                    controller,
                    covariance,
                )
            }
            EstimatorArg::Kalman => {
                let (filter, tuned) = tune_kalman(plant, k, &at, value(e.process_noise_power))
                    .map_err(|err| fail("Kalman filter", &err))?;
                let controller = DigitalController::lqg(k, &filter.transition, &filter.input, &filter.gain);
                let law = LqrLaw {
                    kalman: Some(KalmanFilter {
                        rate_hz: e.rate,
                        transition: rows(&filter.transition),
                        input: rows(&filter.input),
                        gain: rows(&filter.gain),
                        position_noise_power: Some(e.position_noise_power),
                        process_noise_power: Some(tuned.knob),
                    }),
                    ..law
                };
                (
                    law,
                    "kalman",
                    ("process_noise_power", tuned.knob),
                    left_to_tuning(e.process_noise_power),
                    controller,
                    tuned.covariance,
                )
            }
        };
    let stability = SampledLoop::new(plant, &controller, e.rate, 0.0)
        .and_then(|l| l.stability())
        .map_err(|err| CliError::failed(format!("{}: {err}", args.plant.display())))?;
    Ok((
        law,
        Some(EstimatorJson {
            kind,
            rate_hz: e.rate,
            position_noise_power: e.position_noise_power,
            knob: knob.0,
            value: knob.1,
            tuned,
            spectral_radius: stability.radius,
            decay_rate: stability.decay_rate,
            predicted_position_rms: covariance.position_rms(),
            predicted_input_rms: covariance.input_rms(),
        }),
    ))
}

/// Whether a knob was left to the tuning.
fn left_to_tuning(knob: Option<Knob>) -> bool {
    !matches!(knob, Some(Knob::Value(_)))
}

fn predict(
    plant: &models::LinearPlant,
    controller: &DigitalController,
    at: &Conditions,
) -> Result<Covariance, designer::sampled::SampledError> {
    SampledLoop::with_timing(plant, controller, at.rate_hz, &at.timing)?.covariance(&at.noise)
}
