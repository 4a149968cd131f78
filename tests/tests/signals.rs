//! Ctrl-C on the launcher stops the whole set by PID, in order, the plant
//! still writes its partial summary, and nothing is left behind: whether the
//! signal goes to the launcher alone (`kill -INT PID`) or, as a terminal's
//! Ctrl-C does, to its whole process group (the children have groups of
//! their own, so the launcher alone decides the order).

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use stack_tests::reference::Scenario;
use stack_tests::stack::{assert_nothing_left, exclusive, pdp_stack, stack_file, unique_domain};

#[test]
fn interrupting_the_launcher_stops_every_process() {
    interrupt("sigint", false);
}

#[test]
fn ctrl_c_to_the_whole_group_stops_every_process_and_cleans_up() {
    interrupt("sigint-group", true);
}

fn interrupt(tag: &str, whole_group: bool) {
    let _one = exclusive();
    let domain = unique_domain(tag);
    let dir = std::env::temp_dir().join(format!("stack-{domain}"));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let s = Scenario { controller: "controllers/dip-cart-lqr.toml", ..Scenario::pendulum_pdp(60.0) };
    std::fs::write(dir.join("stack.toml"), stack_file(&s, "wall", &domain, &dir)).expect("stack file");
    let summary = dir.join("summary.json");
    let mut launcher = pdp_stack()
        .arg("run")
        .arg(dir.join("stack.toml"))
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()
        .expect("pdp-stack");
    std::thread::sleep(Duration::from_millis(1500));
    // The launcher leads its own group, so its PID is the group's id.
    let target = if whole_group { format!("-{}", launcher.id()) } else { launcher.id().to_string() };
    let kill = Command::new("kill").args(["-INT", "--", &target]).status().expect("kill");
    assert!(kill.success());
    let start = Instant::now();
    let status = loop {
        if let Some(status) = launcher.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > Duration::from_secs(20) {
            // Stop whatever still runs in the domain, then fail.
            let _ = launcher.kill();
            let _ = Command::new("pkill").args(["-KILL", "-f", &format!("--domain[= ]{domain}( |$)")]).status();
            std::thread::sleep(Duration::from_millis(200));
            let _ = bus::cleanup::remove_leftovers(&bus::Domain::new(&domain).expect("domain"));
            let mut text = String::new();
            let _ = launcher.stderr.take().expect("piped").read_to_string(&mut text);
            panic!("the launcher did not stop:\n{text}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(130), "interrupted run must not report success");
    let text = std::fs::read_to_string(&summary).expect("partial summary written");
    let _ = std::fs::remove_dir_all(&dir);
    let json: serde_json::Value = serde_json::from_str(&text).expect("summary JSON");
    assert_eq!(json["completed"], false);
    assert!(json["outcome"]["ticks"].as_u64().expect("ticks") < 60_000);
    assert_nothing_left(&domain);
}
