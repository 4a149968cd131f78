//! Shared output helpers: matrices as rows, numbers for people, JSON.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::error::CliError;

/// A matrix as an array of rows (the files' and JSON's layout).
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// A matrix for people: one bracketed row per line, indented.
pub fn matrix_text(name: &str, m: &DMatrix<f64>) -> String {
    let cells: Vec<Vec<String>> = m.row_iter().map(|r| r.iter().map(|v| format!("{v:.6}")).collect()).collect();
    let width = cells.iter().flatten().map(String::len).max().unwrap_or(0);
    let mut out = format!("{name} =\n");
    for row in cells {
        let row: Vec<String> = row.iter().map(|c| format!("{c:>width$}")).collect();
        out.push_str(&format!("    [{}]\n", row.join(", ")));
    }
    out
}

/// A spectral abscissa as a controller file records it (for information):
/// to 7 significant digits, what the engine guarantees even where the
/// abscissa is ill-conditioned (a design on a cusp of two colliding roots,
/// as the optimized pendulum's, holds it to about 1e-8), so that the files
/// regenerate byte for byte whatever the rounding of the last computation.
pub fn informative(abscissa: f64) -> f64 {
    if !(abscissa.is_finite() && abscissa != 0.0) {
        return abscissa;
    }
    let scale = 10f64.powi(6 - abscissa.abs().log10().floor() as i32);
    (abscissa * scale).round() / scale
}

/// Prints a value as pretty JSON on stdout.
pub fn print_json(value: &impl Serialize) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(CliError::failed)?;
    println!("{text}");
    Ok(())
}

/// A complex root for JSON.
#[derive(Debug, Serialize)]
pub struct RootJson {
    pub re: f64,
    pub im: f64,
    pub multiplicity: usize,
}

impl From<&designer::spectrum::Root> for RootJson {
    fn from(r: &designer::spectrum::Root) -> Self {
        Self { re: r.s.re, im: r.s.im, multiplicity: r.multiplicity }
    }
}

/// A root for people.
pub fn root_text(r: &designer::spectrum::Root) -> String {
    let sign = if r.s.im < 0.0 { '-' } else { '+' };
    let m = if r.multiplicity > 1 { format!("  (multiplicity {})", r.multiplicity) } else { String::new() };
    format!("{:>14.8} {sign} {:.8}i{m}", r.s.re, r.s.im.abs())
}
