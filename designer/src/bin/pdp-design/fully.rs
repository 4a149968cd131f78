//! `pdp-design fully`: PDP design for a fully actuated plant (§3.1, §4.1).

use designer::fully::{FullyActuatedDesign, FullyActuatedError, ModalGains, design_fully};
use designer::modal::ModalError;
use designer::spectrum::SpectrumOptions;
use serde::Serialize;
use wire::{ControllerFile, PdpLaw};

use crate::args::{Format, FullyArgs};
use crate::error::CliError;
use crate::inputs::{LoadedPlant, load_plant, write_file};
use crate::output::{informative, matrix_text, print_json, rows};

#[derive(Serialize)]
struct ModeJson {
    mass: f64,
    stiffness: f64,
    damping: f64,
    kp: f64,
    kdp: f64,
    stable: bool,
    lemma1_stable: Option<bool>,
    abscissa: f64,
}

#[derive(Serialize)]
struct DesignJson {
    plant: String,
    gains: &'static str,
    convention: &'static str,
    tau: f64,
    modes: Vec<ModeJson>,
    modal_matrix: Vec<Vec<f64>>,
    kp: Vec<Vec<f64>>,
    kdp: Vec<Vec<f64>>,
    abscissa: f64,
    stable: bool,
    published: Option<PublishedJson>,
    controller_file: Option<String>,
}

#[derive(Serialize)]
struct PublishedJson {
    source: String,
    modal_kp: Vec<f64>,
    modal_kdp: Vec<f64>,
    abscissa: f64,
}

pub fn run(args: &FullyArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let options = SpectrumOptions::default();
    let (gains, kind) = match (&args.modal_kp, &args.modal_kdp) {
        (Some(kp), Some(kdp)) => (ModalGains::Given { kp: kp.0.clone(), kdp: kdp.0.clone() }, "given"),
        _ => (ModalGains::FastestDecay, "fastest-decay"),
    };
    let design =
        design_fully(&loaded.linear, args.tau, &gains, &options).map_err(|e| explain(&loaded, &args.plant, e))?;
    // Beside an automatic design, the published one for the same plant.
    let published = match (&gains, &loaded.file.published) {
        (ModalGains::FastestDecay, Some(p)) => match (&p.modal_kp, &p.modal_kdp) {
            (Some(kp), Some(kdp)) => {
                let given = ModalGains::Given { kp: kp.clone(), kdp: kdp.clone() };
                let d = design_fully(&loaded.linear, args.tau, &given, &options)
                    .map_err(|e| explain(&loaded, &args.plant, e))?;
                Some(PublishedJson {
                    source: p.source.clone(),
                    modal_kp: kp.clone(),
                    modal_kdp: kdp.clone(),
                    abscissa: d.abscissa,
                })
            }
            _ => None,
        },
        _ => None,
    };
    if let Some(out) = &args.out {
        write_file(out, &controller(&loaded, &design).to_toml_string())?;
    }
    let json = DesignJson {
        plant: loaded.file.name.clone(),
        gains: kind,
        convention: "u = Kp q(t) + Kdp q(t - tau) (§3.1, Eq. 13)",
        tau: design.tau,
        modes: design
            .modes
            .iter()
            .map(|m| ModeJson {
                mass: m.equation.mass,
                stiffness: m.equation.stiffness,
                damping: m.equation.damping,
                kp: m.equation.kp,
                kdp: m.equation.kdp,
                stable: m.stable,
                lemma1_stable: m.lemma1_stable,
                abscissa: m.abscissa,
            })
            .collect(),
        modal_matrix: rows(&design.modal.modal_matrix),
        kp: rows(&design.kp),
        kdp: rows(&design.kdp),
        abscissa: design.abscissa,
        stable: design.abscissa < 0.0,
        published,
        controller_file: args.out.as_ref().map(|p| p.display().to_string()),
    };
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            print_text(&json, &design);
            Ok(())
        }
    }
}

fn print_text(j: &DesignJson, design: &FullyActuatedDesign) {
    println!("Fully actuated PDP design (§3.1) for {}, tau = {} s, {} modal gains", j.plant, j.tau, j.gains);
    println!(
        "{:>4} {:>10} {:>12} {:>10} {:>12} {:>12} {:>9} {:>8} {:>12}",
        "mode", "mass", "stiffness", "damping", "kp", "kdp", "Lemma 1", "stable", "abscissa"
    );
    for (i, m) in j.modes.iter().enumerate() {
        let lemma = m.lemma1_stable.map_or("n/a", |s| if s { "stable" } else { "unstable" });
        println!(
            "{:>4} {:>10.4} {:>12.4} {:>10.4} {:>12.4} {:>12.4} {:>9} {:>8} {:>12.6}",
            i + 1,
            m.mass,
            m.stiffness,
            m.damping,
            m.kp,
            m.kdp,
            lemma,
            if m.stable { "yes" } else { "NO" },
            m.abscissa
        );
    }
    print!("{}", matrix_text("modal matrix T (Eq. 3)", &design.modal.modal_matrix));
    println!("physical gains, {}:", j.convention);
    print!("{}", matrix_text("Kp", &design.kp));
    print!("{}", matrix_text("Kdp", &design.kdp));
    let verdict = if j.stable { "asymptotically stable" } else { "NOT stable" };
    println!("closed loop: spectral abscissa {:.6} 1/s ({verdict})", j.abscissa);
    if let Some(p) = &j.published {
        let ratio = j.abscissa / p.abscissa;
        println!(
            "published design ({}: kp = {:?}, kdp = {:?}): abscissa {:.6} 1/s; this design decays {ratio:.2} times faster",
            p.source, p.modal_kp, p.modal_kdp, p.abscissa
        );
    }
    if let Some(f) = &j.controller_file {
        println!("controller file written: {f}");
    }
}

/// The canonical controller file `u = -P q - D q(t - tau)`, `P = -Kp`, `D = -Kdp`.
fn controller(loaded: &LoadedPlant, design: &FullyActuatedDesign) -> ControllerFile {
    let (p, d) = design.canonical();
    ControllerFile {
        plant: loaded.file.name.clone(),
        dof: loaded.plant.dof(),
        inputs: loaded.plant.inputs(),
        note: format!("pdp-design fully, tau = {} s (§3.1: P = -Kp, D = -Kdp)", design.tau),
        abscissa: Some(informative(design.abscissa)),
        pdp: Some(PdpLaw { tau_s: design.tau, position_gain: rows(&p), delayed_gain: rows(&d) }),
        lqr: None,
    }
}

fn explain(loaded: &LoadedPlant, path: &std::path::Path, e: FullyActuatedError) -> CliError {
    let file = path.display();
    let linear = loaded.file.linear.is_some();
    match e {
        FullyActuatedError::Spectrum(s) => CliError::failed(format!("spectrum: {s}")),
        FullyActuatedError::NotFullyActuated { .. } => {
            CliError::input(format!("{file}: {}: {e}", if linear { "linear.input" } else { "model.kind" }))
        }
        FullyActuatedError::Modal(ModalError::MassNotPositiveDefinite) => {
            CliError::input(format!("{file}: linear.mass: {e}"))
        }
        FullyActuatedError::Modal(ModalError::NotProportionallyDamped { .. }) => {
            CliError::input(format!("{file}: linear.damping: {e}"))
        }
        FullyActuatedError::GainCount { .. } | FullyActuatedError::BadDelay(_) => CliError::input(e),
    }
}
