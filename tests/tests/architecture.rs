//! The dependency rules of ARCHITECTURE.md, checked on the resolved graph
//! (`cargo metadata`, transitively, normal dependencies only): the pure
//! crates never reach iceoryx2 or rerun, nothing real-time reaches rerun,
//! and each workspace crate depends only on the workspace crates its row
//! allows.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

use serde_json::Value;

/// (crate, the workspace crates it may depend on directly).
const ALLOWED: &[(&str, &[&str])] = &[
    ("wire", &[]),
    ("plot", &[]),
    ("models", &["wire"]),
    ("designer", &["wire", "models", "plot"]),
    ("bus", &["wire"]),
    ("plant-proc", &["wire", "models", "bus"]),
    ("noise-proc", &["wire", "bus"]),
    ("controller-proc", &["wire", "bus"]),
    ("recorder", &["wire", "models", "bus"]),
    ("pdp-stack", &["wire", "bus"]),
    ("bridge", &["wire", "bus"]),
    ("bench", &["wire", "bus", "models", "designer", "plot", "plant-proc"]),
    ("stack-tests", &["wire", "bus", "models", "designer", "plant-proc", "noise-proc", "controller-proc"]),
];

/// (crate, the crates that must not be anywhere under it).
const FORBIDDEN: &[(&str, &[&str])] = &[
    ("wire", &["iceoryx2", "rerun"]),
    ("plot", &["iceoryx2", "rerun"]),
    ("models", &["iceoryx2", "rerun"]),
    ("designer", &["iceoryx2", "rerun"]),
    ("bus", &["rerun", "zenoh"]),
    ("plant-proc", &["rerun", "zenoh"]),
    ("noise-proc", &["rerun", "zenoh"]),
    ("controller-proc", &["rerun", "zenoh"]),
    ("pdp-stack", &["rerun", "zenoh"]),
    ("recorder", &["zenoh"]),
    ("bridge", &["rerun"]),
];

/// The resolved graph: package name -> names of its normal dependencies.
fn graph() -> (BTreeMap<String, BTreeSet<String>>, BTreeSet<String>) {
    // This machine's platform only: the crates of other platforms are not
    // downloaded (and do not matter here).
    let rustc = Command::new("rustc").arg("-vV").output().expect("rustc -vV");
    let rustc = String::from_utf8_lossy(&rustc.stdout).into_owned();
    let host = rustc.lines().find_map(|l| l.strip_prefix("host: ")).expect("host triple");
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--offline", "--locked", "--filter-platform", host])
        .current_dir(std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: Value = serde_json::from_slice(&out.stdout).expect("metadata JSON");
    let name_of: BTreeMap<&str, &str> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| (p["id"].as_str().expect("id"), p["name"].as_str().expect("name")))
        .collect();
    let members = meta["workspace_members"].as_array().expect("members");
    let members = members.iter().map(|id| name_of[id.as_str().expect("id")].to_owned()).collect();
    let mut deps = BTreeMap::<String, BTreeSet<String>>::new();
    for node in meta["resolve"]["nodes"].as_array().expect("resolve") {
        let entry = deps.entry(name_of[node["id"].as_str().expect("id")].to_owned()).or_default();
        for d in node["deps"].as_array().expect("deps") {
            let normal = d["dep_kinds"].as_array().expect("dep_kinds").iter().any(|k| k["kind"].is_null());
            if normal {
                entry.insert(name_of[d["pkg"].as_str().expect("pkg")].to_owned());
            }
        }
    }
    (deps, members)
}

/// Whether crate `d` is `family` or one of its parts (`iceoryx2-cal`,
/// rerun's `re_sdk`).
fn is_part_of(d: &str, family: &str) -> bool {
    d == family || d.starts_with(&format!("{family}-")) || (family == "rerun" && d.starts_with("re_"))
}

/// Every crate reachable from `root`.
fn under(deps: &BTreeMap<String, BTreeSet<String>>, root: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![root.to_owned()];
    while let Some(p) = todo.pop() {
        for d in deps.get(&p).into_iter().flatten() {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn workspace_crates_depend_only_on_what_their_row_allows() {
    let (deps, members) = graph();
    for m in &members {
        let Some((_, allowed)) = ALLOWED.iter().find(|(n, _)| n == m) else {
            panic!("crate {m} is missing from ARCHITECTURE.md's table (and this test's)");
        };
        for d in deps[m].iter().filter(|d| members.contains(*d)) {
            assert!(allowed.contains(&d.as_str()), "{m} must not depend on {d} (ARCHITECTURE.md)");
        }
    }
}

#[test]
fn pure_crates_never_reach_iceoryx2_or_rerun() {
    let (deps, _) = graph();
    for (root, forbidden) in FORBIDDEN {
        assert!(deps.contains_key(*root), "{root} is not in the workspace");
        let reach = under(&deps, root);
        for f in *forbidden {
            let hit: Vec<_> = reach.iter().filter(|d| is_part_of(d, f)).collect();
            assert!(hit.is_empty(), "{root} reaches {hit:?} (ARCHITECTURE.md forbids {f} under it)");
        }
    }
    // The check sees the real graph: the recorder does reach rerun.
    assert!(under(&deps, "recorder").contains("rerun"));
    assert!(under(&deps, "bus").contains("iceoryx2"));
    assert!(under(&deps, "bridge").contains("zenoh"));
}

/// Every Rust file of the workspace (not `target/`), with its text.
fn sources(dir: &std::path::Path, out: &mut Vec<(std::path::PathBuf, String)>) {
    for entry in std::fs::read_dir(dir).expect("read the workspace").flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if path.is_dir() && name != "target" && !name.to_string_lossy().starts_with('.') {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push((path.clone(), std::fs::read_to_string(&path).expect("a source file")));
        }
    }
}

/// Checkouts share one target folder (scripts/lib/env.sh), and cargo takes
/// a test binary built by another checkout of the same sources as fresh:
/// a path baked in at compile time would then point into that other
/// checkout (CI's, gone after its run). Tests read the manifest folder at
/// run time instead.
#[test]
fn no_source_bakes_in_the_checkout_s_path() {
    let baked = ["env!(", "\"CARGO_MANIFEST_DIR\")"].concat();
    let mut files = Vec::new();
    sources(stack_tests::reference::root(), &mut files);
    assert!(files.len() > 100, "{} files", files.len());
    let offenders: Vec<_> = files.iter().filter(|(_, text)| text.contains(&baked)).map(|(p, _)| p).collect();
    assert!(offenders.is_empty(), "{baked} in {offenders:?}");
}
