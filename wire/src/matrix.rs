use std::path::Path;

use crate::FileError;

/// A dense real matrix as written in a file: an array of rows.
pub type Matrix = Vec<Vec<f64>>;

/// Checks that `m` is a finite `rows x cols` matrix (`cols = None`: any width, but
/// every row the same); returns its shape.
pub(crate) fn check_shape(
    path: &Path,
    field: &str,
    m: &Matrix,
    rows: Option<usize>,
    cols: Option<usize>,
) -> Result<(usize, usize), FileError> {
    let err = |msg: String| Err(FileError::new(path, field, msg));
    if m.is_empty() {
        return err("must have at least one row".into());
    }
    let width = m[0].len();
    if width == 0 {
        return err("rows must not be empty".into());
    }
    for (i, row) in m.iter().enumerate() {
        if row.len() != width {
            return err(format!("row {i} has {} entries but row 0 has {width}", row.len()));
        }
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return err(format!("entry [{i}][{j}] is not a finite number ({})", row[j]));
        }
    }
    if let Some(r) = rows.filter(|&r| r != m.len()) {
        return err(format!("has {} rows, expected {r}", m.len()));
    }
    if let Some(c) = cols.filter(|&c| c != width) {
        return err(format!("has {width} columns, expected {c}"));
    }
    Ok((m.len(), width))
}

/// Checks symmetry to a relative tolerance of 1e-9.
pub(crate) fn check_symmetric(path: &Path, field: &str, m: &Matrix) -> Result<(), FileError> {
    let scale = m.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs())).max(f64::MIN_POSITIVE);
    for i in 0..m.len() {
        for j in 0..i {
            if (m[i][j] - m[j][i]).abs() > 1e-9 * scale {
                return Err(FileError::new(
                    path,
                    field,
                    format!("must be symmetric, but [{i}][{j}] = {} and [{j}][{i}] = {}", m[i][j], m[j][i]),
                ));
            }
        }
    }
    Ok(())
}

/// Checks positive definiteness by an attempted Cholesky factorization.
pub(crate) fn check_positive_definite(path: &Path, field: &str, m: &Matrix) -> Result<(), FileError> {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let d = m[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if d <= 0.0 || !d.is_finite() {
            return Err(FileError::new(
                path,
                field,
                format!("must be positive definite (Cholesky pivot {j} is {d:.3e})"),
            ));
        }
        l[j][j] = d.sqrt();
        for i in j + 1..n {
            l[i][j] = (m[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_rejects_indefinite_and_accepts_definite() {
        let p = Path::new("t.toml");
        assert!(check_positive_definite(p, "m", &vec![vec![2.0, 1.0], vec![1.0, 2.0]]).is_ok());
        assert!(check_positive_definite(p, "m", &vec![vec![1.0, 2.0], vec![2.0, 1.0]]).is_err());
        assert!(check_positive_definite(p, "m", &vec![vec![0.0]]).is_err());
    }

    #[test]
    fn shape_errors_name_the_row() {
        let p = Path::new("t.toml");
        let e = check_shape(p, "k", &vec![vec![1.0, 2.0], vec![1.0]], None, None).unwrap_err();
        assert!(e.to_string().contains("row 1 has 1 entries"), "{e}");
        let e = check_shape(p, "k", &vec![vec![f64::NAN]], None, None).unwrap_err();
        assert!(e.to_string().contains("not a finite number"), "{e}");
    }
}
