//! Timing model files (`timing/*.toml`): what a target's loop does to the
//! commands, as distributions a lockstep run can replay at any scale
//! (DESIGN.md, Timing). Fitted from a wall run's timing trace
//! (`pdp-timing fit`) or written from a target's published figures.
//!
//! ```toml
//! note = "fitted from out/run.timing (60 s at 1000 Hz)"
//! [latency_us]            # an on-time command's arrival after its tick began
//! probabilities = [0.0, 0.5, 0.99, 1.0]
//! values = [40.0, 70.0, 300.0, 900.0]
//! [misses]
//! probability = 0.002     # a tick's command misses its tick (outside stalls)
//! late_by_us = { constant = 150.0 }   # how far past the tick's end it arrives
//! [stalls]
//! per_second = 0.1        # the plant stalls (Poisson)
//! length_ms = { constant = 20.0 }
//! relay_depth = 16        # a burst of samples beyond this loses the oldest
//! ```
//!
//! Each distribution is `{ constant = x }` or the quantile function through
//! `(probabilities, values)`, linear between the points. Every section but
//! `latency_us` may be left out (no misses, no stalls).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::FileError;

/// A timing model file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimingModel {
    /// Where it came from (free text).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
    /// An on-time command's arrival after the start of its tick, µs.
    pub latency_us: Distribution,
    /// Commands that miss their tick.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misses: Option<Misses>,
    /// Stalls of the plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stalls: Option<Stalls>,
}

/// Commands that miss their tick, independently from tick to tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Misses {
    /// Of a tick's command, in `[0, 1]`.
    pub probability: f64,
    /// How far past its tick's end a missed command arrives, µs.
    pub late_by_us: Distribution,
}

/// The plant stalling (its wake-up late by many ticks), as a Poisson process.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stalls {
    /// Stalls per second (>= 0).
    pub per_second: f64,
    /// Their length, ms.
    pub length_ms: Distribution,
    /// The samples a relay keeps: of a stall's burst, all but the newest
    /// this many are lost (0: none lost).
    #[serde(default)]
    pub relay_depth: u32,
}

/// A distribution of a non-negative quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distribution {
    /// Always this value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constant: Option<f64>,
    /// The quantile function's points: probabilities from 0 to 1, increasing...
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probabilities: Vec<f64>,
    /// ...and the values there, non-decreasing.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<f64>,
}

impl Distribution {
    /// Always `value`.
    pub fn constant(value: f64) -> Self {
        Self { constant: Some(value), probabilities: Vec::new(), values: Vec::new() }
    }

    /// The quantile function through `(probabilities, values)`.
    pub fn quantiles(probabilities: Vec<f64>, values: Vec<f64>) -> Self {
        Self { constant: None, probabilities, values }
    }

    /// The value at probability `u` in `[0, 1]` (inverse-CDF sampling).
    pub fn quantile(&self, u: f64) -> f64 {
        if let Some(c) = self.constant {
            return c;
        }
        let (p, v) = (&self.probabilities, &self.values);
        let i = p.partition_point(|x| *x <= u).clamp(1, p.len() - 1);
        let t = if p[i] > p[i - 1] { ((u - p[i - 1]) / (p[i] - p[i - 1])).clamp(0.0, 1.0) } else { 1.0 };
        v[i - 1] + t * (v[i] - v[i - 1])
    }

    /// The median.
    pub fn median(&self) -> f64 {
        self.quantile(0.5)
    }

    fn validate(&self, path: &Path, field: &str) -> Result<(), FileError> {
        let err = |msg: String| Err(FileError::new(path, field, msg));
        match (self.constant, self.probabilities.is_empty() && self.values.is_empty()) {
            (Some(c), true) => {
                if !(c.is_finite() && c >= 0.0) {
                    return err(format!("constant {c}: must be a finite value >= 0"));
                }
                return Ok(());
            }
            (Some(_), false) => return err("either constant or probabilities and values, not both".into()),
            (None, true) => return err("needs constant, or probabilities and values".into()),
            (None, false) => {}
        }
        let (p, v) = (&self.probabilities, &self.values);
        if p.len() != v.len() || p.len() < 2 {
            return err(format!("{} probabilities and {} values: need the same number, at least 2", p.len(), v.len()));
        }
        if let Some(x) = p.iter().find(|x| !(**x >= 0.0 && **x <= 1.0)) {
            return err(format!("probability {x}: must be in [0, 1]"));
        }
        if p[0] != 0.0 || p[p.len() - 1] != 1.0 || p.windows(2).any(|w| w[1] <= w[0]) {
            return err("probabilities must increase from 0 to 1".into());
        }
        if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
            return err(format!("value {x}: must be a finite value >= 0 (a latency cannot be negative)"));
        }
        if v.windows(2).any(|w| w[1] < w[0]) {
            return err("values must not decrease".into());
        }
        Ok(())
    }
}

impl TimingModel {
    /// Reads and validates the model file at `path`.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let text = crate::error::read_text(path)?;
        Self::from_toml_str(path, &text)
    }

    /// Parses and validates model text.
    pub fn from_toml_str(path: impl AsRef<Path>, text: &str) -> Result<Self, FileError> {
        let path = path.as_ref();
        let model: Self = toml::from_str(text).map_err(|e| FileError::from_toml(path, text, &e))?;
        model.latency_us.validate(path, "latency_us")?;
        if let Some(m) = &model.misses {
            if !(m.probability >= 0.0 && m.probability <= 1.0) {
                return Err(FileError::new(
                    path,
                    "misses.probability",
                    format!("{}: must be in [0, 1]", m.probability),
                ));
            }
            m.late_by_us.validate(path, "misses.late_by_us")?;
        }
        if let Some(s) = &model.stalls {
            if !(s.per_second.is_finite() && s.per_second >= 0.0) {
                return Err(FileError::new(path, "stalls.per_second", format!("{}: must be >= 0", s.per_second)));
            }
            s.length_ms.validate(path, "stalls.length_ms")?;
        }
        Ok(model)
    }

    /// The file's text.
    pub fn to_toml_string(&self) -> String {
        let body = toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialize: {e}\n"));
        format!("# pdp timing model: latency_us (on-time commands), misses, stalls; see wire::timing_model\n{body}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = "[latency_us]\nprobabilities = [0.0, 0.5, 1.0]\nvalues = [40.0, 70.0, 170.0]\n[misses]\nprobability = 0.01\nlate_by_us = { constant = 150.0 }\n";

    #[test]
    fn quantiles_interpolate_and_the_file_round_trips() {
        let m = TimingModel::from_toml_str("m.toml", MODEL).expect("valid");
        assert_eq!(
            (m.latency_us.quantile(0.0), m.latency_us.median(), m.latency_us.quantile(0.75)),
            (40.0, 70.0, 120.0)
        );
        assert_eq!(m.latency_us.quantile(1.0), 170.0);
        let back = TimingModel::from_toml_str("m.toml", &m.to_toml_string()).expect("round trip");
        assert_eq!(back, m);
    }

    #[test]
    fn negative_latencies_and_probabilities_above_one_are_refused() {
        for (text, want) in [
            (MODEL.replace("40.0", "-40.0"), "latency_us: value -40: must be a finite value >= 0"),
            (MODEL.replace("0.01", "1.5"), "misses.probability: 1.5: must be in [0, 1]"),
            (MODEL.replace("[0.0, 0.5, 1.0]", "[0.0, 1.5, 1.0]"), "probability 1.5: must be in [0, 1]"),
            (MODEL.replace("constant = 150.0", "constant = -1.0"), "misses.late_by_us: constant -1"),
            ("[latency_us]\nconstant = 1.0\nvalues = [1.0]\n".into(), "not both"),
            (
                "[latency_us]\nconstant = 1.0\n[stalls]\nper_second = 1.0\nlength_ms = { constant = 2.0 }\nextra = 1\n"
                    .into(),
                "extra",
            ),
        ] {
            let e = TimingModel::from_toml_str("m.toml", &text).expect_err(want).to_string();
            assert!(e.contains(want) && e.starts_with("m.toml: "), "{e}");
        }
    }
}
