//! `pdp-design under`: PDP design for an under-actuated plant (§3.2, §4.2).

use designer::care::CareError;
use designer::critical::Direction;
use designer::noise::SensorNoise;
use designer::sampled::{DigitalController, SampledLoop};
use designer::spectrum::SpectrumOptions;
use designer::under::design::{TauChoice, UnderActuatedDesign, UnderActuatedError, design_under};
use designer::under::noise_optimal::{NoiseOptimalError, NoiseOptimized, optimize_noise};
use designer::under::optimize::{MAX_UNKNOWNS, Optimized, optimize};
use designer::under::step1::Step1Error;
use nalgebra::DMatrix;
use serde::Serialize;
use wire::{ControllerFile, PdpLaw};

use crate::args::{Format, Objective, TauArg, UnderArgs};
use crate::error::CliError;
use crate::inputs::{LoadedPlant, load_plant, write_file};
use crate::output::{informative, print_json, rows};
use crate::weights::weights;

#[derive(Serialize)]
struct Json {
    plant: String,
    convention: &'static str,
    lqr_gain: Vec<Vec<f64>>,
    kp: Vec<Vec<f64>>,
    omega: Vec<f64>,
    eigenpairs: Vec<EigenpairJson>,
    conditions: Conditions,
    sensitivity: Vec<SensitivityJson>,
    kdp: Vec<Vec<f64>>,
    kdp_source: String,
    kdp_feasible: bool,
    critical_delays: Vec<CrossingJson>,
    stable_intervals: Vec<(f64, f64)>,
    stable_interval: Option<(f64, f64)>,
    best_delay: Option<BestJson>,
    tau: f64,
    abscissa: f64,
    optimized: Option<OptimizedJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    noise_optimized: Option<NoiseOptimizedJson>,
    controller_file: Option<String>,
}

/// `--tau auto`: the best delay of the first stable interval, before it is
/// rounded to the tick grid.
#[derive(Serialize)]
struct BestJson {
    tau: f64,
    abscissa: f64,
}

#[derive(Serialize)]
struct EigenpairJson {
    omega: f64,
    s: (f64, f64),
    y: Vec<(f64, f64)>,
    z: Vec<(f64, f64)>,
}

#[derive(Serialize)]
struct Conditions {
    on_imaginary_axis: bool,
    simple: bool,
    a1: bool,
    a2: bool,
}

#[derive(Serialize)]
struct SensitivityJson {
    omega: f64,
    coeffs: Vec<f64>,
    value: f64,
}

#[derive(Serialize)]
struct CrossingJson {
    tau: f64,
    omega: f64,
    direction: &'static str,
}

#[derive(Serialize)]
struct NoiseOptimizedJson {
    kdp: Vec<Vec<f64>>,
    tau: f64,
    abscissa: f64,
    decay_margin: f64,
    position_noise_power: f64,
    predicted_position_rms: Vec<f64>,
    predicted_input_rms: Vec<f64>,
    /// The exact sampled RMS of the design before optimizing.
    design_position_rms: Vec<f64>,
    evaluations: usize,
}

#[derive(Serialize)]
struct OptimizedJson {
    kdp: Vec<Vec<f64>>,
    tau: f64,
    abscissa: f64,
    evaluations: usize,
    failures: usize,
}

pub fn run(args: &UnderArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let (n, m) = (loaded.plant.dof(), loaded.plant.inputs());
    let (q, r) = weights(&args.weights, n, m)?;
    if args.optimize.is_some() && n * m + 1 > MAX_UNKNOWNS {
        return Err(CliError::input(format!(
            "--optimize: {}: Kdp ({m} x {n}) and the delay are {} unknowns, beyond the search budget of {MAX_UNKNOWNS} (Nelder-Mead); give Kdp by Eq. (36) with --kdp, or leave it to Appendix A",
            args.plant.display(),
            n * m + 1
        )));
    }
    let options = SpectrumOptions::default();
    let (kdp, source) = match (&args.kdp, loaded.file.published.as_ref().and_then(|p| p.kdp.as_ref())) {
        (Some(k), _) => (k.0.clone(), "--kdp".to_owned()),
        (None, Some(k)) => (
            k.clone(),
            format!("{} ({})", args.plant.display(), loaded.file.published.as_ref().map_or("", |p| &p.source)),
        ),
        (None, None) => (vec![], String::new()),
    };
    let tau = match args.tau {
        TauArg::Value(t) => TauChoice::Given(t),
        TauArg::Auto => TauChoice::Best,
    };
    let (kdp, source) = if kdp.is_empty() {
        (appendix_a_kdp(&loaded, &q, &r)?, "Appendix A (Eq. A.5, a = 1)".to_owned())
    } else {
        (kdp, source)
    };
    let mut d =
        design_under(&loaded.linear, &q, &r, &kdp, tau, args.tau_max, &options).map_err(|e| explain(&args.plant, e))?;
    if tau == TauChoice::Best {
        d = d.at_delay(&loaded.linear, snap(d.tau, args.tick_rate), &options).map_err(|e| explain(&args.plant, e))?;
    }
    // Undamped: step 1 must leave simple eigenvalues on the imaginary axis;
    // damped (Remark 4): in the open left half plane.
    let damped = loaded.linear.damping.iter().any(|c| *c != 0.0);
    let placed = if damped { d.step1.eigenpairs.iter().all(|e| e.s.re < 0.0) } else { d.step1.on_axis };
    if !(placed && d.step1.simple && d.step1.a1 && d.step1.a2) {
        let want = if damped { "in the left half plane (Remark 4)" } else { "on the imaginary axis" };
        eprintln!(
            "pdp-design: warning: step 1 did not place simple eigenvalues {want} with (A.1) and (A.2) holding; change --q/--r (Remark 5)"
        );
    }
    if let Some((j, value)) = d.violation {
        let s = &d.sensitivity[j];
        return Err(CliError::input(format!(
            "--kdp: violates inequality {} of Eq. (36) for the eigenvalue {:.4}i: {} = {value:.4} is not > 0",
            j + 1,
            s.s.im,
            inequality(&s.coeffs)
        )));
    }
    let interval = d.interval_of_tau();
    let stable: Vec<String> = d.stable_intervals.iter().map(|(a, b)| format!("({a:.6}, {b:.6})")).collect();
    let stable = if stable.is_empty() { "none".to_owned() } else { stable.join(", ") };
    if !d.resolved {
        return Err(CliError::input(format!(
            "--tau {}: the delay is beyond what the spectrum engine resolves (the roots near the imaginary axis need more collocation nodes than its limit): no verdict at this delay; stable delays up to {} s: {stable}",
            d.tau, args.tau_max
        )));
    }
    if interval.is_none() || !(d.abscissa < 0.0) {
        return Err(CliError::input(format!(
            "--tau {}: the loop is not asymptotically stable at this delay (abscissa {:.4}); stable delays up to {} s: {stable}",
            d.tau, d.abscissa, args.tau_max
        )));
    }
    let optimized = (args.optimize == Some(Objective::Decay)).then(|| {
        eprintln!("pdp-design: optimizing Kdp and tau together (about 1000 spectra, some seconds)");
        let rate = Some(args.tick_rate);
        optimize(&loaded.linear, &d.step1.kp, &d.sensitivity, &d.kdp, d.tau, args.tau_max, rate, &options)
    });
    let for_noise = match args.optimize {
        Some(Objective::Noise) => Some(noise_design(args, &loaded, &d)?),
        _ => None,
    };
    if let Some(out) = &args.out {
        let (kdp, tau, abscissa) = match (&optimized, &for_noise) {
            (Some(o), _) => (&o.kdp, o.tau, o.abscissa),
            (None, Some(o)) => (&o.kdp, o.tau, o.abscissa),
            (None, None) => (&d.kdp, d.tau, d.abscissa),
        };
        write_file(out, &controller(&loaded, &d.step1.kp, kdp, tau, abscissa).to_toml_string())?;
    }
    let mut json =
        to_json(&loaded, &d, source, interval, optimized.as_ref(), args.out.as_ref().map(|p| p.display().to_string()));
    json.noise_optimized = for_noise.map(|o| NoiseOptimizedJson {
        kdp: rows(&o.kdp),
        tau: o.tau,
        abscissa: o.abscissa,
        decay_margin: args.decay_margin,
        position_noise_power: args.position_noise_power,
        predicted_position_rms: o.covariance.position_rms(),
        predicted_input_rms: o.covariance.input_rms(),
        design_position_rms: sampled_rms(&loaded, &d, args).unwrap_or_default(),
        evaluations: o.evaluations,
    });
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            print_text(&json);
            Ok(())
        }
    }
}

/// The noise-optimal design (`--optimize noise`) from the design `d`.
fn noise_design(args: &UnderArgs, loaded: &LoadedPlant, d: &UnderActuatedDesign) -> Result<NoiseOptimized, CliError> {
    if !(d.abscissa <= -args.decay_margin) {
        return Err(CliError::input(format!(
            "--decay-margin {}: the design's abscissa {:.4} 1/s does not meet it: lower --decay-margin",
            args.decay_margin, d.abscissa
        )));
    }
    eprintln!("pdp-design: optimizing Kdp and tau together for the least predicted angle RMS (some seconds)");
    let noise = noise_of(args);
    optimize_noise(
        &loaded.linear,
        &d.step1.kp,
        &d.sensitivity,
        &d.kdp,
        d.tau,
        args.tau_max,
        args.tick_rate,
        &noise,
        args.decay_margin,
    )
    .map_err(|e| match e {
        e @ NoiseOptimalError::StartTooSlow { .. } => {
            CliError::input(format!("--decay-margin {}: {e}", args.decay_margin))
        }
        e => CliError::failed(e),
    })
}

fn noise_of(args: &UnderArgs) -> SensorNoise {
    SensorNoise { position_power: args.position_noise_power, velocity_power: 0.0, sample_time_s: 1.0 / args.tick_rate }
}

/// The exact sampled RMS of the design `d` itself, for comparison.
fn sampled_rms(loaded: &LoadedPlant, d: &UnderActuatedDesign, args: &UnderArgs) -> Option<Vec<f64>> {
    let taps = (d.tau * args.tick_rate).round().max(1.0) as usize;
    let c = DigitalController::pdp(&(&d.step1.kp + &d.kdp), &-&d.kdp, taps);
    let l = SampledLoop::new(&loaded.linear, &c, args.tick_rate, 0.0).ok()?;
    Some(l.covariance(&noise_of(args)).ok()?.position_rms())
}

/// `tau` rounded to a whole number of ticks (at least one).
fn snap(tau: f64, rate_hz: f64) -> f64 {
    (tau * rate_hz).round().max(1.0) / rate_hz
}

/// Appendix A's constructive Kdp: the least-norm solution of `c_j . Kdp = 1`.
fn appendix_a_kdp(loaded: &LoadedPlant, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Vec<f64>, CliError> {
    let step1 = designer::under::step1::position_feedback(&loaded.linear, q, r)
        .map_err(|e| CliError::input(format!("{}: {e}", loaded.file.name)))?;
    let s = designer::under::sensitivity::sensitivities(&loaded.linear, &step1.eigenpairs);
    let width = s.first().map_or(0, |x| x.coeffs.len());
    let c = DMatrix::from_fn(s.len(), width, |i, j| s[i].coeffs[j]);
    let ones = nalgebra::DVector::from_element(s.len(), 1.0);
    let k = (&c * c.transpose()).try_inverse().map(|inv| c.transpose() * inv * ones);
    k.map(|k| k.iter().copied().collect()).ok_or_else(|| {
        CliError::input("the inequalities of Eq. (36) have no common solution ((A.1) or (A.2) fails; Remark 5)")
    })
}

fn inequality(coeffs: &[f64]) -> String {
    coeffs
        .iter()
        .enumerate()
        .map(|(i, c)| {
            format!(
                "{}{:.4} kdp{}",
                if i == 0 {
                    ""
                } else if *c < 0.0 {
                    " - "
                } else {
                    " + "
                },
                if i == 0 { *c } else { c.abs() },
                i + 1
            )
        })
        .collect()
}

fn to_json(
    loaded: &LoadedPlant,
    d: &UnderActuatedDesign,
    kdp_source: String,
    interval: Option<(f64, f64)>,
    optimized: Option<&Optimized>,
    controller_file: Option<String>,
) -> Json {
    let pair = |v: &nalgebra::Complex<f64>| (v.re, v.im);
    Json {
        plant: loaded.file.name.clone(),
        convention: "u = -Kp q(t) - Kdp [q(t) - q(t - tau)] (§3.2, Eqs. 26-27)",
        lqr_gain: rows(&d.step1.lqr_gain),
        kp: rows(&d.step1.kp),
        omega: d.step1.eigenpairs.iter().map(|e| e.s.im).collect(),
        eigenpairs: d
            .step1
            .eigenpairs
            .iter()
            .map(|e| EigenpairJson {
                omega: e.s.im,
                s: pair(&e.s),
                y: e.right.iter().map(pair).collect(),
                z: e.left.iter().map(pair).collect(),
            })
            .collect(),
        conditions: Conditions {
            on_imaginary_axis: d.step1.on_axis,
            simple: d.step1.simple,
            a1: d.step1.a1,
            a2: d.step1.a2,
        },
        sensitivity: d
            .sensitivity
            .iter()
            .map(|s| SensitivityJson { omega: s.s.im, coeffs: s.coeffs.clone(), value: s.value(&d.kdp) })
            .collect(),
        kdp: rows(&d.kdp),
        kdp_source,
        kdp_feasible: d.violation.is_none(),
        critical_delays: d
            .critical_delays
            .iter()
            .map(|c| CrossingJson {
                tau: c.tau,
                omega: c.omega,
                direction: match c.direction {
                    Direction::Destabilizing => "destabilizing",
                    Direction::Stabilizing => "stabilizing",
                },
            })
            .collect(),
        stable_intervals: d.stable_intervals.clone(),
        stable_interval: interval,
        best_delay: d.best.map(|(tau, abscissa)| BestJson { tau, abscissa }),
        tau: d.tau,
        abscissa: d.abscissa,
        optimized: optimized.map(|o| OptimizedJson {
            kdp: rows(&o.kdp),
            tau: o.tau,
            abscissa: o.abscissa,
            evaluations: o.evaluations,
            failures: o.failures,
        }),
        noise_optimized: None,
        controller_file,
    }
}

fn print_text(j: &Json) {
    println!("Under-actuated PDP design (§3.2) for {}; {}", j.plant, j.convention);
    println!("step 1 (Eqs. 57-62): LQR K_sf = {:?}", j.lqr_gain[0]);
    println!("  position gain Kp = {:?}", j.kp);
    let c = &j.conditions;
    println!(
        "  eigenvalues on the imaginary axis: {}, simple: {}, (A.1) z^T B != 0: {}, (A.2) y independent: {}",
        c.on_imaginary_axis, c.simple, c.a1, c.a2
    );
    for e in &j.eigenpairs {
        println!(
            "  s = {:.4}i: y = {:?}, z = {:?}",
            e.omega,
            e.y.iter().map(|v| v.0).collect::<Vec<_>>(),
            e.z.iter().map(|v| v.0).collect::<Vec<_>>()
        );
    }
    println!("step 2 (Eq. 36): every eigenvalue moves left as tau grows from 0 iff");
    for (i, s) in j.sensitivity.iter().enumerate() {
        println!("  ({}) {} > 0   [s = {:.4}i; here {:.4}]", i + 1, inequality(&s.coeffs), s.omega, s.value);
    }
    println!("  Kdp = {:?} from {}: {}", j.kdp, j.kdp_source, if j.kdp_feasible { "feasible" } else { "INFEASIBLE" });
    println!("critical delays (Eqs. 37-42):");
    for c in &j.critical_delays {
        println!("  tau = {:.6} s, omega = {:.6} rad/s, {}", c.tau, c.omega, c.direction);
    }
    let intervals: Vec<String> = j.stable_intervals.iter().map(|(a, b)| format!("({a:.6}, {b:.6})")).collect();
    println!("stable delays: {}", intervals.join(", "));
    if let Some(b) = &j.best_delay {
        println!(
            "best delay of the first stable interval: tau = {:.6} s (spectral abscissa {:.6} 1/s), rounded to the tick grid:",
            b.tau, b.abscissa
        );
    }
    println!("tau = {:.6} s: spectral abscissa {:.6} 1/s", j.tau, j.abscissa);
    if let Some(o) = &j.noise_optimized {
        println!(
            "optimized for noise (Kdp and tau together, abscissa at most -{}): Kdp = {:?}, tau = {:.6} s, abscissa {:.6} 1/s; predicted at position noise power {:e} (exact sampled loop): rms {:?} (the design above: {:?}), u rms {:?}; {} points scored",
            o.decay_margin,
            o.kdp,
            o.tau,
            o.abscissa,
            o.position_noise_power,
            o.predicted_position_rms,
            o.design_position_rms,
            o.predicted_input_rms,
            o.evaluations
        );
    }
    if let Some(o) = &j.optimized {
        println!(
            "optimized (Kdp and tau together): Kdp = {:?}, tau = {:.6} s, abscissa {:.6} 1/s ({:.2} times the decay rate of the design above; {} spectra)",
            o.kdp,
            o.tau,
            o.abscissa,
            o.abscissa / j.abscissa,
            o.evaluations
        );
        if o.failures > 0 {
            println!(
                "  ({} of those spectra could not be computed, even with the engine's retries: scored as the worst points)",
                o.failures
            );
        }
    }
    if let Some(f) = &j.controller_file {
        println!("controller file written: {f}");
    }
}

/// The canonical controller file: `P = Kp + Kdp`, `D = -Kdp` (Eq. 28).
fn controller(loaded: &LoadedPlant, kp: &DMatrix<f64>, kdp: &DMatrix<f64>, tau: f64, abscissa: f64) -> ControllerFile {
    ControllerFile {
        plant: loaded.file.name.clone(),
        dof: loaded.plant.dof(),
        inputs: loaded.plant.inputs(),
        note: format!("pdp-design under, tau = {tau} s (§3.2: P = Kp + Kdp, D = -Kdp)"),
        abscissa: Some(informative(abscissa)),
        pdp: Some(PdpLaw { tau_s: tau, position_gain: rows(&(kp + kdp)), delayed_gain: rows(&-kdp) }),
        lqr: None,
    }
}

fn explain(path: &std::path::Path, e: UnderActuatedError) -> CliError {
    match e {
        UnderActuatedError::Step1(Step1Error::Lqr(
            c @ (CareError::NotStabilizable { .. } | CareError::NotDetectable { .. }),
        )) => CliError::input(format!(
            "{}: the plant cannot be stabilized from its inputs (LQR, Eq. 57): {c}",
            path.display()
        )),
        UnderActuatedError::KdpShape { .. } => CliError::input(format!("--kdp: {e}")),
        UnderActuatedError::NoStableDelay { .. } => CliError::input(format!("--kdp: {e}")),
        UnderActuatedError::Step1(Step1Error::Weights(w)) => CliError::input(format!("--q/--r: {w}")),
        other => CliError::failed(other),
    }
}
