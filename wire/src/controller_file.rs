//! Controller files: `controllers/*.toml`, written by `pdp-design`.
//!
//! One canonical law per kind, whatever convention the paper's section used:
//! - PDP: `u(t) = -P q(t) - D q(t - tau)`;
//! - LQR: `u(t) = -K [q(t); q'(t)]`, the state read from the sensor, or,
//!   for a controller that sees positions only, estimated from them: by a
//!   first-order filtered derivative (`[lqr.filtered_derivative]`) or by a
//!   steady-state discrete Kalman filter at the tick rate (`[lqr.kalman]`:
//!   LQG).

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

/// `u(t) = -K [q(t); q'(t)]`, or `u_k = -K x̂_k` with the state estimated
/// from the positions (at most one estimator).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LqrLaw {
    /// K, m x 2n.
    pub state_gain: Matrix,
    /// Velocities from a first-order filtered derivative of the positions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filtered_derivative: Option<FilteredDerivative>,
    /// The state from a steady-state discrete Kalman filter of the positions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kalman: Option<KalmanFilter>,
}

/// `v_k = a v_{k-1} + (1 - a) (y_k - y_{k-1}) / h` with `a = exp(-h / T)`:
/// the derivative `s / (T s + 1)` with its pole matched at the tick `h`
/// (T → 0 is the backward difference).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilteredDerivative {
    /// The filter's time constant T, s (> 0).
    pub time_constant_s: f64,
}

/// A steady-state Kalman filter of `x_{k+1} = Φ x_k + Γ u_k + w_k`,
/// `y_k = [I 0] x_k + v_k` at one tick rate (current-estimator form):
/// `x̄_k = Φ x̂_{k-1} + Γ u_{k-1}`, `x̂_k = x̄_k + L (y_k - [I 0] x̄_k)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KalmanFilter {
    /// The tick rate it was designed for, Hz (it runs at no other).
    pub rate_hz: f64,
    /// Φ, 2n x 2n: the plant over one tick.
    pub transition: Matrix,
    /// Γ, 2n x m: a command held over one tick.
    pub input: Matrix,
    /// L, 2n x n: the measurement update's gain.
    pub gain: Matrix,
    /// The position noise power the design assumed, rad² s (information).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_noise_power: Option<f64>,
    /// The process noise power the design assumed: white noise on each
    /// input, (input unit)² s (information; the design knob).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub process_noise_power: Option<f64>,
}

impl ControllerFile {
    /// Reads, parses and validates the controller file at `path`.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let text = crate::error::read_text(path)?;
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
                l.validate_estimator(path, n, m)
            }
            _ => Err(FileError::new(path, "file", "needs exactly one of [pdp] and [lqr]")),
        }
    }
}

impl LqrLaw {
    /// The law reading a velocity sensor, `u = -K [q; q']`.
    pub fn with_sensor(state_gain: Matrix) -> Self {
        Self { state_gain, filtered_derivative: None, kalman: None }
    }

    /// Whether the state is estimated from the positions alone.
    pub fn is_position_only(&self) -> bool {
        self.filtered_derivative.is_some() || self.kalman.is_some()
    }

    fn validate_estimator(&self, path: &Path, n: usize, m: usize) -> Result<(), FileError> {
        if let Some(f) = &self.filtered_derivative {
            if self.kalman.is_some() {
                return Err(FileError::new(path, "lqr", "at most one of [lqr.filtered_derivative] and [lqr.kalman]"));
            }
            if !(f.time_constant_s.is_finite() && f.time_constant_s > 0.0) {
                return Err(FileError::new(
                    path,
                    "lqr.filtered_derivative.time_constant_s",
                    format!("must be a finite time > 0, got {}", f.time_constant_s),
                ));
            }
        }
        if let Some(k) = &self.kalman {
            if !(k.rate_hz.is_finite() && k.rate_hz > 0.0) {
                return Err(FileError::new(
                    path,
                    "lqr.kalman.rate_hz",
                    format!("must be a rate > 0, got {}", k.rate_hz),
                ));
            }
            check_shape(path, "lqr.kalman.transition", &k.transition, Some(2 * n), Some(2 * n))?;
            check_shape(path, "lqr.kalman.input", &k.input, Some(2 * n), Some(m))?;
            check_shape(path, "lqr.kalman.gain", &k.gain, Some(2 * n), Some(n))?;
            for (field, v) in
                [("position_noise_power", k.position_noise_power), ("process_noise_power", k.process_noise_power)]
            {
                if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                    return Err(FileError::new(path, format!("lqr.kalman.{field}"), format!("must be >= 0, got {v}")));
                }
            }
        }
        Ok(())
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

    fn lqg() -> ControllerFile {
        let i2 = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        ControllerFile {
            plant: "x".into(),
            dof: 1,
            inputs: 1,
            note: String::new(),
            abscissa: None,
            pdp: None,
            lqr: Some(LqrLaw {
                kalman: Some(KalmanFilter {
                    rate_hz: 1000.0,
                    transition: i2,
                    input: vec![vec![0.0], vec![1e-3]],
                    gain: vec![vec![0.5], vec![2.0]],
                    position_noise_power: Some(1e-10),
                    process_noise_power: Some(1.0),
                }),
                ..LqrLaw::with_sensor(vec![vec![3.0, 4.0]])
            }),
        }
    }

    #[test]
    fn estimators_round_trip_and_are_checked() {
        let c = lqg();
        let text = c.to_toml_string();
        assert!(text.contains("[lqr.kalman]"), "{text}");
        assert_eq!(ControllerFile::from_toml_str("c.toml", &text).unwrap(), c);
        let mut bad = lqg();
        bad.lqr.as_mut().unwrap().kalman.as_mut().unwrap().gain = vec![vec![1.0]];
        let e = ControllerFile::from_toml_str("c.toml", &bad.to_toml_string()).unwrap_err();
        assert!(e.to_string().contains("lqr.kalman.gain: has 1 rows, expected 2"), "{e}");
        let mut both = lqg();
        both.lqr.as_mut().unwrap().filtered_derivative = Some(FilteredDerivative { time_constant_s: 0.01 });
        let e = ControllerFile::from_toml_str("c.toml", &both.to_toml_string()).unwrap_err();
        assert!(e.to_string().contains("at most one of"), "{e}");
        let text = "plant = \"x\"\ndof = 1\ninputs = 1\n[lqr]\nstate_gain = [[1.0, 2.0]]\n[lqr.filtered_derivative]\ntime_constant_s = 0.0\n";
        let e = ControllerFile::from_toml_str("c.toml", text).unwrap_err();
        assert!(e.to_string().contains("lqr.filtered_derivative.time_constant_s: must be a finite time > 0"), "{e}");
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
