use super::*;

fn study() -> Study {
    let c = |id: &str, velocity| Contender {
        id: id.into(),
        label: id.into(),
        file: "x.toml".into(),
        velocity,
        velocity_power_ratio: 1.0,
    };
    let e = |timing: Timing, levels: &[f64]| Experiment { timing, levels: levels.to_vec() };
    Study {
        plant: "plants/dip-cart.toml".into(),
        rate_hz: 1000.0,
        duration_s: 10.0,
        window_start_s: 2.0,
        initial: vec![0.0, 0.0],
        seeds: vec![1, 2],
        contenders: vec![c("pdp", Velocity::None), c("lqr", Velocity::Difference)],
        experiments: vec![
            e(Timing::Ideal, &[1e-10, 1e-9]),
            e(Timing::Replay, &[1e-9]),
            e(Timing::Wall, &[1e-10, 1e-9]),
            e(Timing::Misses { probability: 1e-3 }, &[1e-10]),
        ],
        timing_model: None,
    }
}

/// Wall runs first (replays need their traces); within a (timing, level,
/// seed) every controller side by side, sharing the noise and the timing.
#[test]
fn runs_are_wall_first_and_pair_the_controllers() {
    let runs = study().runs(Path::new("out/x"));
    assert_eq!(runs.len(), 2 * 2 * (2 + 2 + 1 + 1));
    assert!(runs[..8].iter().all(|r| r.experiment == 2) && runs[8..].iter().all(|r| r.experiment != 2));
    assert_eq!((runs[0].id.as_str(), runs[1].id.as_str()), ("wall_pdp_1e-10_s1", "wall_lqr_1e-10_s1"));
    assert_eq!(runs[0].timing_out.as_deref(), Some(Path::new("out/x/traces/wall_pdp_1e-10_s1.timing")));
    let replay = runs.iter().find(|r| r.id == "replay_lqr_1e-9_s2").expect("a replay run");
    assert_eq!(replay.replay.as_deref(), Some(Path::new("out/x/traces/wall_lqr_1e-9_s2.timing")));
    let misses = runs.iter().find(|r| r.id == "misses-1e-3_pdp_1e-10_s2").expect("a misses run");
    assert_eq!(misses.replay.as_deref(), Some(Path::new("out/x/traces/misses-1e-3_s2.timing")));
    let ids: std::collections::HashSet<_> = runs.iter().map(|r| &r.id).collect();
    assert_eq!(ids.len(), runs.len(), "ids are unique");
    let synthesized = study().synthesized(Path::new("out/x"));
    assert_eq!(synthesized.len(), 2, "one trace per seed, shared by the controllers: {synthesized:?}");
}

#[test]
fn timings_parse_and_name_themselves() {
    for (text, id) in [
        ("wall", "wall"),
        ("misses:1e-3", "misses-1e-3"),
        ("model:2", "model-x2"),
        ("model:1:no-jitter:no-lost", "model-x1-no-jitter-no-lost"),
    ] {
        assert_eq!(Timing::parse(text).map(|t| t.id()), Ok(id.to_owned()), "{text}");
    }
    for bad in ["model", "model:-1", "model:1:no-wind", "misses:2", "fast", "ideal:3"] {
        assert!(Timing::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn a_replay_without_its_wall_runs_is_refused() {
    let mut s = study();
    s.experiments[1].levels = vec![1e-8];
    assert!(s.check().unwrap_err().contains("replay at P = 1e-8"));
    s.experiments.retain(|e| e.timing != Timing::Wall && e.timing != Timing::Replay);
    s.experiments.push(Experiment { timing: Timing::Model { scale: 1.0, without: vec![] }, levels: vec![1e-9] });
    assert!(s.check().unwrap_err().contains("needs wall runs"));
}

#[test]
fn the_repository_has_the_pendulum_and_manipulator_contenders() {
    let root = Path::new(&std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")).join("..");
    let c = Study::default_contenders(&root.join("plants/dip-cart.toml"), &root.join("controllers")).unwrap();
    let ids: Vec<&str> = c.iter().map(|c| c.id.as_str()).collect();
    assert!(ids.starts_with(&["pdp-paper", "pdp-optimized"]) && ids.contains(&"lqr-difference"), "{ids:?}");
    let m = Study::default_contenders(&root.join("plants/manipulator.toml"), &root.join("controllers")).unwrap();
    assert_eq!(m[0].file, root.join("controllers/manipulator-paper.toml"));
    let missing = Study::default_contenders(&root.join("plants/nowhere.toml"), &root.join("controllers"));
    assert!(missing.unwrap_err().contains("nowhere-pdp-paper.toml"));
}
