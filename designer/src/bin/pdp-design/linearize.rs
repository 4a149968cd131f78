//! `pdp-design linearize`: the linear plant {M, C, K, B} at the upright
//! equilibrium (for the paper's models, Eqs. 47-48 and 55-56).

use serde::Serialize;

use crate::args::{Format, LinearizeArgs};
use crate::error::CliError;
use crate::inputs::load_plant;
use crate::output::{matrix_text, print_json, rows};

#[derive(Serialize)]
struct LinearizeJson {
    plant: String,
    coordinates: Vec<String>,
    mass: Vec<Vec<f64>>,
    damping: Vec<Vec<f64>>,
    stiffness: Vec<Vec<f64>>,
    input: Vec<Vec<f64>>,
}

pub fn run(args: &LinearizeArgs, format: Format) -> Result<(), CliError> {
    let loaded = load_plant(&args.plant)?;
    let l = &loaded.linear;
    match format {
        Format::Json => print_json(&LinearizeJson {
            plant: loaded.file.name.clone(),
            coordinates: loaded.plant.coordinates(),
            mass: rows(&l.mass),
            damping: rows(&l.damping),
            stiffness: rows(&l.stiffness),
            input: rows(&l.input),
        }),
        Format::Text | Format::Csv => {
            println!("{}: M q'' + C q' + K q = B u, q = [{}]", loaded.file.name, loaded.plant.coordinates().join(", "));
            for (name, m) in [("M", &l.mass), ("C", &l.damping), ("K", &l.stiffness), ("B", &l.input)] {
                print!("{}", matrix_text(name, m));
            }
            Ok(())
        }
    }
}
