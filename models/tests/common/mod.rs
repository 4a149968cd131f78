//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::Path;

use models::Plant;
use wire::{PlantFile, TwoLinkParams};

/// Loads `plants/<name>.toml` of the workspace.
pub fn load(name: &str) -> (PlantFile, Plant) {
    // At run time, not `env!`: a test binary built in another checkout
    // sharing the target folder would otherwise read that checkout's files.
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("run by cargo test, which sets CARGO_MANIFEST_DIR");
    let path = format!("{dir}/../plants/{name}.toml");
    let file = PlantFile::load(Path::new(&path)).expect("the workspace's plant files are valid");
    let plant = Plant::from_file(&file);
    (file, plant)
}

/// Table 1's parameters as read from a plant file.
pub fn params(file: &PlantFile) -> TwoLinkParams {
    match &file.model {
        Some(wire::ModelSpec::Manipulator(p) | wire::ModelSpec::DipCart(p)) => *p,
        None => panic!("not a mechanism"),
    }
}

/// Asserts that `computed` rounds to the published `printed` value: that they
/// differ by at most half a unit in the last printed digit. Prints both.
pub fn assert_printed(label: &str, computed: f64, printed: &str) {
    let value: f64 = printed.parse().expect("a number");
    let decimals = printed.split('.').nth(1).map_or(0, str::len);
    let half_unit = 0.5 * 10f64.powi(-(decimals as i32));
    let diff = (computed - value).abs();
    println!(
        "{label:>10}: computed {computed:>+.12}  published {printed:>12}  (diff {diff:.1e}, {:.1e} relative)",
        diff / value.abs()
    );
    assert!(diff <= half_unit * (1.0 + 1e-9), "{label}: {computed} does not round to {printed}");
}

/// Asserts `|a - b| <= rel * max(|a|, |b|)`, printing both.
pub fn assert_rel(label: &str, computed: f64, want: f64, rel: f64) {
    let diff = (computed - want).abs();
    let scale = computed.abs().max(want.abs());
    println!(
        "{label:>10}: computed {computed:>+.15e}  closed form {want:>+.15e}  ({:.1e} relative)",
        diff / scale.max(f64::MIN_POSITIVE)
    );
    assert!(diff <= rel * scale, "{label}: {computed} vs {want}");
}

/// A small deterministic generator (xorshift64*), uniform in [lo, hi).
pub struct Rng(u64);

impl Rng {
    /// Seeded generator.
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }

    /// Uniform sample in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        lo + (hi - lo) * (bits as f64 / (1u64 << 53) as f64)
    }
}
