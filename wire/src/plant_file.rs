//! Plant files: `plants/*.toml`.
//!
//! A plant file holds exactly one of two tables:
//! - `[model]`: a nonlinear mechanism of the paper with its physical
//!   parameters (`kind = "manipulator"`, Eqs. 45-46, or `kind = "dip-cart"`,
//!   Eq. 54);
//! - `[linear]`: `M q'' + C q' + K q = B u` given by its matrices.

use std::path::Path;

use serde::Deserialize;

use crate::FileError;
use crate::matrix::{Matrix, check_positive_definite, check_shape, check_symmetric};

/// A parsed and validated plant file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantFile {
    /// A short name (defaults to the file stem).
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// A nonlinear mechanism of the paper.
    pub model: Option<ModelSpec>,
    /// A linear plant given by its matrices.
    pub linear: Option<LinearPlantSpec>,
    /// A published design for this plant, printed beside the designer's own
    /// for comparison.
    pub published: Option<PublishedDesign>,
}

/// A design published for a plant (for instance the paper's), in the
/// convention of the section it comes from.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PublishedDesign {
    /// Where it is published (e.g. "Liu & Hu 2008, Eq. (51)").
    pub source: String,
    /// The delay tau, s.
    pub tau: f64,
    /// §3.1: modal position gains kp_j (`v_j = kp_j y_j + kdp_j y_j(t - tau)`).
    pub modal_kp: Option<Vec<f64>>,
    /// §3.1: modal delayed position gains kdp_j.
    pub modal_kdp: Option<Vec<f64>>,
    /// §3.2: the delayed gain Kdp (one input), `u = -Kp q - Kdp [q - q(t - tau)]`.
    pub kdp: Option<Vec<f64>>,
}

/// The paper's mechanisms (their physical parameters are Table 1's).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ModelSpec {
    /// The two-link robotic manipulator under direct drive (§4.1, Eqs. 45-46);
    /// torques at both joints.
    Manipulator(ManipulatorParams),
    /// The double inverted pendulum on a cart (§4.2, Eq. 54); the input is the
    /// cart's acceleration.
    DipCart(DipCartParams),
}

/// Parameters of the paper's two-link mechanisms (Table 1). Link 1 is a
/// uniform rod of mass `link1_mass` and length `link1_length` (L1 = 2 l1),
/// carrying the lump mass at its far end, where link 2 (a uniform rod) is
/// pinned.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoLinkParams {
    /// m1, kg.
    pub link1_mass: f64,
    /// m2, kg.
    pub link2_mass: f64,
    /// m3, kg (at the joint between the links).
    pub lump_mass: f64,
    /// L1 = 2 l1, m.
    pub link1_length: f64,
    /// L2 = 2 l2, m.
    pub link2_length: f64,
    /// g, m/s^2.
    pub gravity: f64,
}

/// Parameters of the manipulator (§4.1).
pub type ManipulatorParams = TwoLinkParams;
/// Parameters of the double inverted pendulum on a cart (§4.2).
pub type DipCartParams = TwoLinkParams;

/// `M q'' + C q' + K q = B u` given by its matrices, each an array of rows.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearPlantSpec {
    /// M, n x n, symmetric positive definite.
    pub mass: Matrix,
    /// K, n x n, symmetric.
    pub stiffness: Matrix,
    /// C, n x n (optional; zero when absent).
    pub damping: Option<Matrix>,
    /// B, n x m.
    pub input: Matrix,
    /// Names of the coordinates (optional; `q1`, `q2`, ... when absent).
    pub coordinates: Option<Vec<String>>,
}

impl PlantFile {
    /// Reads, parses and validates the plant file at `path`.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let text = crate::error::read_text(path)?;
        Self::from_toml_str(path, &text)
    }

    /// Parses and validates plant-file text; `path` is used in messages and
    /// for the default name.
    pub fn from_toml_str(path: impl AsRef<Path>, text: &str) -> Result<Self, FileError> {
        let path = path.as_ref();
        let mut file: Self = toml::from_str(text).map_err(|e| FileError::from_toml(path, text, &e))?;
        if file.name.is_empty() {
            file.name = path.file_stem().map_or("plant".into(), |s| s.to_string_lossy().into());
        }
        file.validate(path)?;
        Ok(file)
    }

    /// Number of degrees of freedom n.
    pub fn dof(&self) -> usize {
        match (&self.model, &self.linear) {
            (_, Some(l)) => l.mass.len(),
            _ => 2,
        }
    }

    /// Number of inputs m.
    pub fn inputs(&self) -> usize {
        match (&self.model, &self.linear) {
            (_, Some(l)) => l.input.first().map_or(0, Vec::len),
            (Some(ModelSpec::DipCart(_)), None) => 1,
            _ => 2,
        }
    }

    /// Names of the coordinates.
    pub fn coordinates(&self) -> Vec<String> {
        match (&self.model, &self.linear) {
            (_, Some(l)) => {
                l.coordinates.clone().unwrap_or_else(|| (1..=l.mass.len()).map(|i| format!("q{i}")).collect())
            }
            _ => vec!["theta1".into(), "theta2".into()],
        }
    }

    fn validate(&self, path: &Path) -> Result<(), FileError> {
        match (&self.model, &self.linear) {
            (Some(_), Some(_)) => Err(FileError::new(path, "file", "has both [model] and [linear]; give exactly one")),
            (None, None) => Err(FileError::new(path, "file", "has neither [model] nor [linear]; give exactly one")),
            (Some(ModelSpec::Manipulator(p) | ModelSpec::DipCart(p)), None) => p.validate(path),
            (None, Some(l)) => l.validate(path),
        }?;
        if let Some(p) = &self.published {
            p.validate(path, self.dof())?;
        }
        Ok(())
    }
}

impl PublishedDesign {
    fn validate(&self, path: &Path, dof: usize) -> Result<(), FileError> {
        if !(self.tau.is_finite() && self.tau > 0.0) {
            return Err(FileError::new(path, "published.tau", format!("must be a finite delay > 0, got {}", self.tau)));
        }
        for (name, v) in [("modal_kp", &self.modal_kp), ("modal_kdp", &self.modal_kdp), ("kdp", &self.kdp)] {
            if let Some(v) = v {
                if v.len() != dof {
                    return Err(FileError::new(
                        path,
                        format!("published.{name}"),
                        format!("has {} values for {dof} coordinates", v.len()),
                    ));
                }
                if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                    return Err(FileError::new(
                        path,
                        format!("published.{name}"),
                        format!("{x} is not a finite number"),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl TwoLinkParams {
    fn validate(&self, path: &Path) -> Result<(), FileError> {
        let fields = [
            ("link1_mass", self.link1_mass),
            ("link2_mass", self.link2_mass),
            ("lump_mass", self.lump_mass),
            ("link1_length", self.link1_length),
            ("link2_length", self.link2_length),
            ("gravity", self.gravity),
        ];
        for (name, v) in fields {
            let ok = v.is_finite() && if name == "lump_mass" { v >= 0.0 } else { v > 0.0 };
            if !ok {
                return Err(FileError::new(
                    path,
                    format!("model.{name}"),
                    format!("must be a finite positive number, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

impl LinearPlantSpec {
    fn validate(&self, path: &Path) -> Result<(), FileError> {
        let (n, _) = check_shape(path, "linear.mass", &self.mass, None, None)?;
        check_shape(path, "linear.mass", &self.mass, Some(n), Some(n))?;
        check_symmetric(path, "linear.mass", &self.mass)?;
        check_positive_definite(path, "linear.mass", &self.mass)?;
        check_shape(path, "linear.stiffness", &self.stiffness, Some(n), Some(n))?;
        check_symmetric(path, "linear.stiffness", &self.stiffness)?;
        if let Some(c) = &self.damping {
            check_shape(path, "linear.damping", c, Some(n), Some(n))?;
        }
        check_shape(path, "linear.input", &self.input, Some(n), None)?;
        if let Some(names) = &self.coordinates
            && names.len() != n
        {
            return Err(FileError::new(
                path,
                "linear.coordinates",
                format!("has {} names for {n} coordinates", names.len()),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<PlantFile, FileError> {
        PlantFile::from_toml_str("p.toml", text)
    }

    const LINEAR: &str =
        "[linear]\nmass = [[2.0, 0.0], [0.0, 1.0]]\nstiffness = [[1.0, 0.5], [0.5, 1.0]]\ninput = [[1.0], [0.0]]\n";

    #[test]
    fn linear_plant_parses() {
        let p = parse(LINEAR).unwrap();
        assert_eq!((p.dof(), p.inputs(), p.name.as_str()), (2, 1, "p"));
        assert_eq!(p.coordinates(), vec!["q1", "q2"]);
    }

    #[test]
    fn model_plant_parses_and_rejects_unknown_fields() {
        let good = "[model]\nkind = \"dip-cart\"\nlink1_mass = 0.035\nlink2_mass = 0.1302\nlump_mass = 0.223\nlink1_length = 0.185\nlink2_length = 0.51\ngravity = 9.8\n";
        let p = parse(good).unwrap();
        assert_eq!((p.dof(), p.inputs()), (2, 1));
        let typo = good.replace("gravity", "gravty");
        let e = parse(&typo).unwrap_err().to_string();
        assert!(e.contains("gravty"), "{e}");
        let bad_kind = good.replace("dip-cart", "crane");
        assert!(parse(&bad_kind).unwrap_err().to_string().contains("crane"));
        let negative = good.replace("0.185", "-0.185");
        let e = parse(&negative).unwrap_err().to_string();
        assert!(e.contains("model.link1_length"), "{e}");
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (LINEAR.replace("[0.5, 1.0]]\ni", "[0.7, 1.0]]\ni"), "linear.stiffness: must be symmetric"),
            (LINEAR.replace("[[2.0, 0.0]", "[[-2.0, 0.0]"), "linear.mass: must be positive definite"),
            (LINEAR.replace("[[1.0], [0.0]]", "[[1.0]]"), "linear.input: has 1 rows, expected 2"),
            (LINEAR.replace("stiffness", "stifness"), "stifness"),
            (LINEAR.replace("input = [[1.0], [0.0]]\n", ""), "missing field `input`"),
            (LINEAR.replace("2.0, 0.0", "nan, 0.0"), "not a finite number"),
            ("x = ".to_owned(), "line 1"),
            ("".to_owned(), "neither [model] nor [linear]"),
        ];
        for (text, want) in cases {
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains(want), "want {want:?} in {e:?}");
            assert!(!e.contains('\n'), "one line: {e:?}");
        }
    }
}
