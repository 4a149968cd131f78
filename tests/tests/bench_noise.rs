//! `scripts/bench-noise.sh` end to end on a small lockstep study (ideal
//! timing and random misses): the whole report is written, an interrupted
//! or missing run is redone on resume and reproduces its lockstep result
//! exactly, finished runs are not redone, and bad flags are one line with
//! status 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use stack_tests::reference::root;
use stack_tests::stack::{bin_dir, exclusive};

fn bench(out: &Path, extra: &[&str]) -> Output {
    Command::new(root().join("scripts/bench-noise.sh"))
        .args(["--timings", "ideal,misses:1e-3", "--levels", "1e-9", "--contenders", "pdp-paper,lqr-sensor"])
        .args(["--seeds", "2", "--duration", "2", "--no-recordings"])
        .arg("--out")
        .arg(out)
        .args(extra)
        .env("PDP_BIN", bin_dir())
        .current_dir(root())
        .output()
        .expect("bench-noise.sh")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bench-noise-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("file written");
    serde_json::from_str(&text).expect("valid JSON")
}

#[test]
fn a_small_study_writes_its_report_and_resumes() {
    let _one = exclusive();
    let out = scratch("resume");
    let first = bench(&out, &[]);
    let stderr = String::from_utf8_lossy(&first.stderr);
    assert!(first.status.success(), "{stderr}");
    assert!(stderr.contains("8 runs in") && stderr.contains("8 to run"), "{stderr}");
    for f in ["report.md", "results.json", "results.csv", "traces/misses-1e-3_s2.timing"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let results = json(&out.join("results.json"));
    assert_eq!(results["runs_done"], 8);
    let csv = std::fs::read_to_string(out.join("results.csv")).expect("results.csv");
    let widths: Vec<usize> = csv.lines().map(|l| l.split(',').count()).collect();
    assert_eq!(widths.len(), 9, "a header and one row per run");
    assert!(widths.iter().all(|w| *w == widths[0]), "every row as wide as the header: {widths:?}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Seeds: 1, 2.") && report.contains("## Verdict per timing"), "{report}");
    assert!(report.contains("| misses 1e-3 | 1e-9 |"), "a verdict row for the misses: {report}");

    // One run lost, one left unfinished: exactly those two are redone, and
    // lockstep gives the same outcome again.
    let runs = out.join("runs");
    let lost = runs.join("misses-1e-3_pdp-paper_1e-9_s2.json");
    let before = json(&lost)["outcome"].clone();
    std::fs::remove_file(&lost).unwrap();
    let unfinished = runs.join("ideal_lqr-sensor_1e-9_s1.json");
    let text = std::fs::read_to_string(&unfinished).unwrap().replace("\"completed\": true", "\"completed\": false");
    std::fs::write(&unfinished, text).unwrap();
    let again = bench(&out, &[]);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{stderr}");
    assert!(stderr.contains("(6 already done): 2 to run"), "{stderr}");
    assert_eq!(json(&lost)["outcome"], before, "a redone lockstep run reproduces its outcome");

    // Other flags into the same folder would mix two studies.
    let other = bench(&out, &["--seeds", "3"]);
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert_eq!(other.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("holds a different study") && stderr.lines().count() == 1, "{stderr}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_flags_are_one_line_and_status_2() {
    let out = scratch("bad");
    for (flags, expected) in [
        (&["--timings", "fast"][..], "--timings fast: use wall, ideal, replay"),
        (&["--timings", "replay@1e-6"][..], "--timings replay at P = 1e-6: needs the wall runs at that level"),
        (&["--timings", "misses:2"][..], "--timings misses:2: a probability above 1"),
        (&["--contenders", "pid"][..], "--contenders pid: not among"),
        (&["--timing-model", "nowhere.toml"][..], "nowhere.toml: file: cannot read"),
        (&["--levels", "-1e-9"][..], "--levels -1e-9: every noise power must be a positive number"),
        (&["--seeds", "0"][..], "--seeds 0: needs at least one seed"),
        (&["--plant", "plants/nowhere.toml"][..], "plants/nowhere.toml"),
        (&["--bogus", "x"][..], "unknown option --bogus"),
        (&["--seeds"][..], "--seeds: needs a value"),
    ] {
        let o = bench(&out, flags);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(stderr.contains(expected), "{flags:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{flags:?}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
