//! A linear plant `M q'' + C q' + K q = B u` given by its matrices (the form
//! the paper's design works on, Eqs. 1 and 47/55), of any size.

use nalgebra::{DMatrix, DVectorView, DVectorViewMut};
use wire::{LinearPlantSpec, Matrix};

use crate::ModelError;

/// A linear plant `M q'' + C q' + K q = B u` (the paper's Eq. 1 with the
/// damping `C` of §3.3 allowed), with `M⁻¹K`, `M⁻¹C` and `M⁻¹B` precomputed
/// so that [`LinearModel::acceleration`] is three allocation-free
/// matrix-vector products.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    mass: DMatrix<f64>,
    damping: DMatrix<f64>,
    stiffness: DMatrix<f64>,
    input: DMatrix<f64>,
    minv_k: DMatrix<f64>,
    minv_c: DMatrix<f64>,
    minv_b: DMatrix<f64>,
    coordinates: Vec<String>,
}

impl LinearModel {
    /// Builds `M q'' + C q' + K q = B u` (`C = 0` when `damping` is `None`),
    /// with coordinates named `q1`, `q2`, ...
    ///
    /// `M` (n x n) must be symmetric (to 1e-9 relative) and positive definite;
    /// `K` and `C` must be n x n and `B` n x m; every entry finite.
    pub fn new(
        mass: DMatrix<f64>,
        damping: Option<DMatrix<f64>>,
        stiffness: DMatrix<f64>,
        input: DMatrix<f64>,
    ) -> Result<Self, ModelError> {
        let n = mass.nrows();
        if n == 0 || mass.ncols() != n {
            return Err(shape("linear.mass", format!("must be square and non-empty, is {}x{}", n, mass.ncols())));
        }
        let damping = damping.unwrap_or_else(|| DMatrix::zeros(n, n));
        for (field, m, cols) in [
            ("linear.mass", &mass, Some(n)),
            ("linear.damping", &damping, Some(n)),
            ("linear.stiffness", &stiffness, Some(n)),
            ("linear.input", &input, None),
        ] {
            if m.nrows() != n || cols.is_some_and(|c| m.ncols() != c) {
                let want = cols.map_or_else(|| format!("{n}xm"), |c| format!("{n}x{c}"));
                return Err(shape(field, format!("is {}x{}, expected {want}", m.nrows(), m.ncols())));
            }
            if m.iter().any(|v| !v.is_finite()) {
                return Err(ModelError::NotFinite { field });
            }
        }
        let scale = mass.amax();
        if (&mass - mass.transpose()).amax() > 1e-9 * scale {
            return Err(shape("linear.mass", "must be symmetric".into()));
        }
        let chol = mass.clone().cholesky().ok_or(ModelError::MassNotPositiveDefinite)?;
        Ok(Self {
            minv_k: chol.solve(&stiffness),
            minv_c: chol.solve(&damping),
            minv_b: chol.solve(&input),
            mass,
            damping,
            stiffness,
            input,
            coordinates: (1..=n).map(|i| format!("q{i}")).collect(),
        })
    }

    /// Builds the plant of a `[linear]` table of a plant file (rows as
    /// written there; `coordinates` as given or `q1`, `q2`, ...).
    pub fn from_spec(spec: &LinearPlantSpec) -> Result<Self, ModelError> {
        let damping = spec.damping.as_ref().map(|c| dmatrix("linear.damping", c)).transpose()?;
        let model = Self::new(
            dmatrix("linear.mass", &spec.mass)?,
            damping,
            dmatrix("linear.stiffness", &spec.stiffness)?,
            dmatrix("linear.input", &spec.input)?,
        )?;
        match &spec.coordinates {
            Some(names) => model.with_coordinates(names.clone()),
            None => Ok(model),
        }
    }

    /// Renames the coordinates (one name per degree of freedom).
    pub fn with_coordinates(mut self, names: Vec<String>) -> Result<Self, ModelError> {
        if names.len() != self.dof() {
            let detail = format!("has {} names for {} coordinates", names.len(), self.dof());
            return Err(shape("linear.coordinates", detail));
        }
        self.coordinates = names;
        Ok(self)
    }

    /// Number of degrees of freedom n.
    pub fn dof(&self) -> usize {
        self.mass.nrows()
    }

    /// Number of inputs m.
    pub fn inputs(&self) -> usize {
        self.input.ncols()
    }

    /// Names of the coordinates.
    pub fn coordinates(&self) -> &[String] {
        &self.coordinates
    }

    /// `M`, n x n.
    pub fn mass(&self) -> &DMatrix<f64> {
        &self.mass
    }

    /// `C`, n x n (zero when the plant has no damping).
    pub fn damping(&self) -> &DMatrix<f64> {
        &self.damping
    }

    /// `K`, n x n.
    pub fn stiffness(&self) -> &DMatrix<f64> {
        &self.stiffness
    }

    /// `B`, n x m.
    pub fn input(&self) -> &DMatrix<f64> {
        &self.input
    }

    /// The terms of `M q'' + p = B u` that are not inertia: `p = C q' + K q`.
    ///
    /// # Panics
    /// If a slice is shorter than n.
    pub fn bias(&self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let n = self.dof();
        let mut out = DVectorViewMut::from_slice(out, n);
        out.gemv(1.0, &self.stiffness, &DVectorView::from_slice(q, n), 0.0);
        out.gemv(1.0, &self.damping, &DVectorView::from_slice(qd, n), 1.0);
    }

    /// `q'' = M⁻¹B u - M⁻¹C q' - M⁻¹K q`, from the matrices precomputed at
    /// construction; allocation-free.
    ///
    /// # Panics
    /// If a slice is shorter than n (m for `u`).
    pub fn acceleration(&self, q: &[f64], qd: &[f64], u: &[f64], qdd: &mut [f64]) {
        let n = self.dof();
        let mut out = DVectorViewMut::from_slice(qdd, n);
        out.fill(0.0);
        out.gemv(1.0, &self.minv_b, &DVectorView::from_slice(u, self.inputs()), 1.0);
        out.gemv(-1.0, &self.minv_c, &DVectorView::from_slice(qd, n), 1.0);
        out.gemv(-1.0, &self.minv_k, &DVectorView::from_slice(q, n), 1.0);
    }

    /// `E = ½ q'ᵀ M q' + ½ qᵀ K q` (conserved when `C = 0` and `u = 0`, for
    /// symmetric `K`); allocation-free.
    pub fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let n = self.dof();
        let mut e = 0.0;
        for j in 0..n {
            for i in 0..n {
                e += qd[i] * self.mass[(i, j)] * qd[j] + q[i] * self.stiffness[(i, j)] * q[j];
            }
        }
        0.5 * e
    }
}

fn shape(field: &'static str, detail: String) -> ModelError {
    ModelError::Shape { field, detail }
}

/// A file's array of rows as a matrix (rows must be non-empty and equally long).
fn dmatrix(field: &'static str, rows: &Matrix) -> Result<DMatrix<f64>, ModelError> {
    let ncols = rows.first().map_or(0, Vec::len);
    if ncols == 0 {
        return Err(shape(field, "must have at least one non-empty row".into()));
    }
    if let Some(i) = rows.iter().position(|r| r.len() != ncols) {
        return Err(shape(field, format!("row {i} has {} entries, row 0 has {ncols}", rows[i].len())));
    }
    Ok(DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_matrices() {
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]);
        let k = DMatrix::identity(2, 2);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        assert!(LinearModel::new(m.clone(), None, k.clone(), b.clone()).is_ok());
        let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(LinearModel::new(indefinite, None, k.clone(), b.clone()), Err(ModelError::MassNotPositiveDefinite));
        let e = LinearModel::new(m.clone(), None, DMatrix::identity(3, 3), b.clone());
        assert!(matches!(e, Err(ModelError::Shape { field: "linear.stiffness", .. })), "{e:?}");
        let mut nan = k.clone();
        nan[(0, 1)] = f64::NAN;
        let e = LinearModel::new(m.clone(), Some(nan), k.clone(), b.clone());
        assert_eq!(e, Err(ModelError::NotFinite { field: "linear.damping" }));
        let e = LinearModel::new(m, None, k, b).and_then(|p| p.with_coordinates(vec!["x".into()]));
        assert!(matches!(e, Err(ModelError::Shape { field: "linear.coordinates", .. })), "{e:?}");
        let e = dmatrix("linear.input", &vec![vec![1.0], vec![]]);
        assert!(matches!(e, Err(ModelError::Shape { .. })), "{e:?}");
    }
}
