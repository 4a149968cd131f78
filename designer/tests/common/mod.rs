//! Helpers shared by the command-line tests: run `pdp-design`, read its JSON,
//! write scratch files, and check bad-input behaviour.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

/// A plant file of the repository.
pub fn plant(name: &str) -> String {
    format!("{}/../plants/{name}", std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR"))
}

/// Runs `pdp-design` with `args`.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pdp-design")).args(args).output().expect("run pdp-design")
}

/// Runs `pdp-design`, expects success, returns its JSON.
pub fn json(args: &[&str]) -> Value {
    let out = run(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// A JSON number.
pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A scratch file unique to this test process and `tag`.
pub fn scratch(tag: &str, name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pdp-design-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("scratch file");
    path
}

/// `pdp-design sweep` of Fig. 6 as the README runs it (JSON).
pub fn fig6_sweep() -> Value {
    let dip = plant("dip-cart.toml");
    json(&["sweep", "--plant", &dip, "--kdp", "13.4,-22.5", "--tau-max", "0.3", "--points", "301", "--format", "json"])
}

/// `pdp-design fully` with the paper's modal gains (Eqs. 49-53), JSON.
pub fn fully_with_the_papers_gains() -> Value {
    let manipulator = plant("manipulator.toml");
    let gains = ["--tau", "0.1", "--modal-kp=-200,-240", "--modal-kdp=80,100", "--format", "json"];
    json(&[&["fully", "--plant", manipulator.as_str()][..], &gains[..]].concat())
}

/// `pdp-design simulate` of Fig. 3 (the manipulator from (0.1, -0.1) rad,
/// 5 s) under `controller`, JSON.
pub fn fig3_simulation(controller: &str) -> Value {
    let manipulator = plant("manipulator.toml");
    let from = ["--initial", "0.1,-0.1", "--duration", "5", "--format", "json"];
    json(&[&["simulate", "--plant", manipulator.as_str(), "--controller", controller][..], &from[..]].concat())
}

/// Runs `args`, expects exit status 2 and one line on stderr containing
/// every piece of `wants`, and no panic.
pub fn bad(args: &[&str], wants: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for w in wants {
        assert!(err.contains(w), "{args:?}: want {w:?} in {err:?}");
    }
}
