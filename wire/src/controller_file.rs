//! Controller files: `controllers/*.toml`, written by `pdp-design`.
//!
//! One canonical law per kind, whatever convention the paper's section used:
//! - PDP: `u(t) = -P q(t) - D q(t - tau)`;
//! - LQR: `u(t) = -K [q(t); q'(t)]`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::FileError;
use crate::matrix::{Matrix, check_shape};

/// A parsed and validated controller file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Name of the plant it was designed for.
    pub plant: String,
    /// Degrees of freedom n of that plant.
    pub dof: usize,
    /// Inputs m of that plant.
    pub inputs: usize,
    /// How it was made (free text).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
    /// Spectral abscissa of the designed linear closed loop (information).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub abscissa: Option<f64>,
    /// A PDP law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pdp: Option<PdpLaw>,
    /// An LQR law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lqr: Option<LqrLaw>,
}

/// `u(t) = -P q(t) - D q(t - tau)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdpLaw {
    /// The delay tau, s (> 0).
    pub tau_s: f64,
    /// P, m x n.
    pub position_gain: Matrix,
    /// D, m x n.
    pub delayed_gain: Matrix,
}

/// `u(t) = -K [q(t); q'(t)]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LqrLaw {
    /// K, m x 2n.
    pub state_gain: Matrix,
}

impl ControllerFile {
    /// Reads, parses and validates the controller file at `path`.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| FileError::new(path, "file", format!("cannot read: {e}")))?;
        Self::from_toml_str(path, &text)
    }

    /// Parses and validates controller-file text.
    pub fn from_toml_str(path: impl AsRef<Path>, text: &str) -> Result<Self, FileError> {
        let path = path.as_ref();
        let file: Self = toml::from_str(text).map_err(|e| FileError::from_toml(path, text, &e))?;
        file.validate(path)?;
        Ok(file)
    }

    /// The file's text (TOML).
    pub fn to_toml_string(&self) -> String {
        let body = toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialize: {e}\n"));
        format!("# u = -P q(t) - D q(t - tau) (pdp) or u = -K [q; q'] (lqr)\n{body}")
    }

    /// Checks that this controller fits a plant of `dof` coordinates and
    /// `inputs` inputs.
    pub fn check_fits(&self, path: &Path, dof: usize, inputs: usize) -> Result<(), FileError> {
        if self.dof != dof || self.inputs != inputs {
            return Err(FileError::new(
                path,
                "dof/inputs",
                format!(
                    "controller is for {} coordinates and {} inputs, but the plant has {dof} and {inputs}",
                    self.dof, self.inputs
                ),
            ));
        }
        Ok(())
    }

    fn validate(&self, path: &Path) -> Result<(), FileError> {
        let (n, m) = (self.dof, self.inputs);
        if n == 0 || m == 0 {
            return Err(FileError::new(path, "dof/inputs", "must both be at least 1"));
        }
        match (&self.pdp, &self.lqr) {
            (Some(p), None) => {
                if !(p.tau_s.is_finite() && p.tau_s > 0.0) {
                    return Err(FileError::new(
                        path,
                        "pdp.tau_s",
                        format!("must be a finite delay > 0, got {}", p.tau_s),
                    ));
                }
                check_shape(path, "pdp.position_gain", &p.position_gain, Some(m), Some(n))?;
                check_shape(path, "pdp.delayed_gain", &p.delayed_gain, Some(m), Some(n))?;
                Ok(())
            }
            (None, Some(l)) => {
                check_shape(path, "lqr.state_gain", &l.state_gain, Some(m), Some(2 * n))?;
                Ok(())
            }
            _ => Err(FileError::new(path, "file", "needs exactly one of [pdp] and [lqr]")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pdp() -> ControllerFile {
        ControllerFile {
            plant: "dip-cart".into(),
            dof: 2,
            inputs: 1,
            note: "test".into(),
            abscissa: Some(-0.5),
            pdp: Some(PdpLaw {
                tau_s: 0.14,
                position_gain: vec![vec![54.4562, -54.9579]],
                delayed_gain: vec![vec![-13.4, 22.5]],
            }),
            lqr: None,
        }
    }

    #[test]
    fn round_trips_through_toml() {
        let c = pdp();
        let back = ControllerFile::from_toml_str("c.toml", &c.to_toml_string()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn rejects_bad_delay_shapes_and_fit() {
        let mut c = pdp();
        c.pdp.as_mut().unwrap().tau_s = 0.0;
        let e = ControllerFile::from_toml_str("c.toml", &c.to_toml_string()).unwrap_err();
        assert!(e.to_string().contains("pdp.tau_s"), "{e}");
        let mut c = pdp();
        c.pdp.as_mut().unwrap().delayed_gain = vec![vec![1.0]];
        let e = ControllerFile::from_toml_str("c.toml", &c.to_toml_string()).unwrap_err();
        assert!(e.to_string().contains("pdp.delayed_gain: has 1 columns, expected 2"), "{e}");
        let e = pdp().check_fits(Path::new("c.toml"), 4, 1).unwrap_err();
        assert!(e.to_string().contains("plant has 4"), "{e}");
    }
}
