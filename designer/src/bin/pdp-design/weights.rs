//! Step 1's weights from `--q` and `--r` (defaults: the paper's Q = I, r = 1).

use nalgebra::{DMatrix, DVector};

use crate::args::{List, Weights};
use crate::error::CliError;

/// `(Q, R)` for a plant of `n` coordinates and `m` inputs.
pub fn weights(w: &Weights, n: usize, m: usize) -> Result<(DMatrix<f64>, DMatrix<f64>), CliError> {
    Ok((diagonal("--q", w.q.as_ref(), 2 * n)?, diagonal("--r", w.r.as_ref(), m)?))
}

fn diagonal(flag: &str, v: Option<&List>, size: usize) -> Result<DMatrix<f64>, CliError> {
    let values = match v.map(|l| l.0.as_slice()) {
        None => vec![1.0; size],
        Some([x]) => vec![*x; size],
        Some(xs) if xs.len() == size => xs.to_vec(),
        Some(xs) => return Err(CliError::input(format!("{flag}: give 1 or {size} values, got {}", xs.len()))),
    };
    if let Some(x) = values.iter().find(|x| !(**x > 0.0)) {
        return Err(CliError::input(format!("{flag}: weights must be > 0, got {x}")));
    }
    Ok(DMatrix::from_diagonal(&DVector::from_vec(values)))
}
