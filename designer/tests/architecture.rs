//! The dependency direction of README's architecture table, checked on the
//! workspace's own manifests (`cargo metadata`): libraries never reach the
//! processes, nothing real-time reaches rerun, nothing reaches the benchmark, and the designer never
//! touches IPC (iceoryx2 is optional in `wire`, behind its `bus` feature,
//! and the designer does not turn that feature on).

use std::process::Command;

use serde_json::Value;

/// (crate, what it may depend on among workspace crates and the heavy
/// runtime crates).
const ALLOWED: &[(&str, &[&str])] = &[
    ("wire", &["iceoryx2"]),
    ("models", &["wire"]),
    ("designer", &["wire", "models"]),
    ("plant-proc", &["wire", "models"]),
    ("noise-proc", &["wire"]),
    ("controller-proc", &["wire"]),
    ("recorder", &["wire", "models", "iceoryx2", "rerun"]),
    ("bench", &["wire", "models", "designer", "plant-proc"]),
];

const WATCHED: &[&str] = &[
    "wire",
    "models",
    "designer",
    "plant-proc",
    "noise-proc",
    "controller-proc",
    "recorder",
    "bench",
    "stack-tests",
    "iceoryx2",
    "rerun",
];

#[test]
fn dependencies_point_the_right_way() {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: Value = serde_json::from_slice(&out.stdout).expect("metadata JSON");
    let packages = meta["packages"].as_array().expect("packages");
    assert!(packages.len() >= 3);
    for p in packages {
        let name = p["name"].as_str().expect("name");
        let Some((_, allowed)) = ALLOWED.iter().find(|(n, _)| *n == name) else {
            assert_eq!(name, "stack-tests", "crate {name} is missing from the architecture table");
            continue;
        };
        for d in p["dependencies"].as_array().expect("dependencies") {
            let dep = d["name"].as_str().expect("dependency name");
            let dev = d["kind"].as_str() == Some("dev");
            if WATCHED.contains(&dep) && !dev {
                assert!(allowed.contains(&dep), "{name} must not depend on {dep} (README, Architecture)");
            }
            if name == "wire" && dep == "iceoryx2" {
                assert_eq!(d["optional"], true, "wire's iceoryx2 must stay behind the `bus` feature");
            }
            let features = d["features"].as_array().expect("features");
            if ["wire", "models", "designer"].contains(&name) && dep == "wire" {
                assert!(!features.iter().any(|f| f == "bus"), "{name} must not turn on wire's bus feature");
            }
        }
    }
}
