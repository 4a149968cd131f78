//! `pdp-design mode`: the roots of one PDP mode (Eqs. 7 and 16) and
//! Lemma 1's verdict.

use designer::mode::ModalEquation;
use designer::spectrum::SpectrumOptions;
use serde::Serialize;

use crate::args::{Format, ModeArgs};
use crate::error::CliError;
use crate::output::{RootJson, print_json, root_text};

#[derive(Serialize)]
struct ModeJson {
    unstable_roots: usize,
    abscissa: f64,
    lemma1_stable: Option<bool>,
    roots: Vec<RootJson>,
}

pub fn run(args: &ModeArgs, format: Format) -> Result<(), CliError> {
    let mode = ModalEquation {
        mass: args.mass,
        damping: args.damping,
        stiffness: args.stiffness,
        kp: args.kp,
        kdp: args.kdp,
        tau: args.tau,
    };
    let options = SpectrumOptions::default();
    let unstable = mode.unstable_roots(&options)?;
    let spectrum = mode.rightmost(args.window.unwrap_or(3.0 / args.tau), &options)?;
    let json = ModeJson {
        unstable_roots: unstable.unstable_count(),
        abscissa: spectrum.abscissa(),
        lemma1_stable: mode.lemma1_stable(),
        roots: spectrum.roots.iter().map(RootJson::from).collect(),
    };
    match format {
        Format::Json => print_json(&json),
        Format::Text | Format::Csv => {
            println!(
                "{} s^2 + {} s + ({} - {}) - {} e^(-{} s) = 0",
                args.mass, args.damping, args.stiffness, args.kp, args.kdp, args.tau
            );
            let lemma = json.lemma1_stable.map_or("does not apply (damped)", |s| if s { "stable" } else { "unstable" });
            println!("roots with Re >= 0: {}    Lemma 1: {lemma}", json.unstable_roots);
            println!("spectral abscissa: {:.10}", json.abscissa);
            println!("rightmost roots (Re >= {:.4}):", spectrum.right_of);
            for r in &spectrum.roots {
                println!("  {}", root_text(r));
            }
            Ok(())
        }
    }
}
