//! Bad input stops the set at start with one clear line and a non-zero
//! status, and leaves nothing behind.

use std::process::Command;

use stack_tests::reference::{Scenario, root};
use stack_tests::stack::{bin_dir, launcher_refusing, run_stack};

fn dip(controller: &'static str, rate: u32) -> Scenario {
    Scenario {
        plant: "plants/dip-cart.toml",
        controller,
        rate,
        duration: 1.0,
        initial: vec![0.05, 0.05],
        noise_power: 0.0,
        seed: 1,
        velocity_noise_power: 0.0,
        velocity: controller_proc::Velocity::Sensor,
        fault_nan_from: None,
    }
}

#[test]
fn a_controller_that_does_not_fit_the_plant_stops_the_set() {
    // The manipulator's controller has two inputs; the cart has one.
    // pdp-stack refuses it before any process starts.
    let run = run_stack(&dip("controllers/manipulator-paper.toml", 1000), "lockstep", &[]);
    assert_eq!(run.output.status.code(), Some(2), "{}", run.stderr());
    let stderr = run.stderr();
    assert!(stderr.starts_with("pdp-stack: ") && stderr.contains("manipulator-paper.toml: dof/inputs"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
}

#[test]
fn a_delay_that_is_not_whole_ticks_is_refused() {
    // 0.14 s at 625 Hz is 87.5 ticks.
    let run = run_stack(&dip("controllers/dip-cart-pdp-paper.toml", 625), "lockstep", &[]);
    assert_eq!(run.output.status.code(), Some(2), "{}", run.stderr());
    assert!(run.stderr().contains("not a whole number of ticks"), "{}", run.stderr());
}

#[test]
fn unsafe_domain_names_are_refused_by_every_program() {
    let plant = root().join("plants/dip-cart.toml");
    let controller = root().join("controllers/dip-cart-lqr.toml");
    for domain in ["a/b", "..", "../x", "x.y", "a b", "x_y", "-x", "*"] {
        let programs: [(&str, Vec<String>); 3] = [
            (
                "plant-proc",
                vec![
                    "--plant".into(),
                    plant.display().to_string(),
                    "--rate=1000".into(),
                    "--duration=1".into(),
                    "--mode=lockstep".into(),
                    "--initial=0,0".into(),
                ],
            ),
            ("noise-proc", vec![]),
            (
                "controller-proc",
                vec![
                    "--plant".into(),
                    plant.display().to_string(),
                    "--controller".into(),
                    controller.display().to_string(),
                    "--rate=1000".into(),
                ],
            ),
        ];
        for (program, args) in programs {
            let out = Command::new(bin_dir().join(program))
                .args(&args)
                .arg(format!("--domain={domain}"))
                .output()
                .expect(program);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{program} --domain {domain:?}: {stderr}");
            assert_eq!(stderr.lines().count(), 1, "{stderr}");
            assert!(stderr.starts_with(&format!("{program}: --domain")), "{stderr}");
        }
        let out = launcher_refusing(&[&format!("run.domain={domain}")]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "run.domain {domain:?}: {stderr}");
        assert!(stderr.starts_with("pdp-stack: ") && stderr.contains(": run.domain: "), "{stderr}");
    }
}

#[test]
fn flags_of_plant_proc_are_checked_one_line_each() {
    let plant = root().join("plants/dip-cart.toml");
    let cases: [(&str, &str, &str); 5] = [
        ("--rate", "300", "--rate 300"),
        ("--duration", "-1", "--duration -1"),
        ("--initial", "0.1", "--initial: 1 values"),
        ("--initial", "0.1,nan", "--initial: NaN"),
        ("--window-start", "9", "--window-start 9"),
    ];
    for (flag, value, expected) in cases {
        let mut flags = vec![("--rate", "1000"), ("--duration", "2"), ("--initial", "0,0"), ("--mode", "lockstep")];
        flags.retain(|(f, _)| *f != flag);
        flags.push((flag, value));
        let args: Vec<String> =
            flags.iter().map(|(f, v)| format!("{f}={v}")).chain(["--domain=t-flags".to_owned()]).collect();
        let out = Command::new(bin_dir().join("plant-proc"))
            .arg("--plant")
            .arg(&plant)
            .args(&args)
            .output()
            .expect("plant-proc");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}: {stderr}");
        assert!(stderr.contains(expected) && stderr.lines().count() == 1, "{flag} {value}: {stderr}");
    }
}

#[test]
fn launcher_cpu_list_is_checked() {
    for cpus in ["x", "0;1", "$(id)"] {
        let out = launcher_refusing(&[&format!("placement.cpus={cpus}")]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "placement.cpus {cpus}: {stderr}");
        let want = format!(": placement.cpus: {cpus}: ");
        assert!(stderr.starts_with("pdp-stack: ") && stderr.contains(&want) && stderr.lines().count() == 1, "{stderr}");
    }
}
