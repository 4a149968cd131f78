//! A stack across two hosts (`[hosts]`): each host runs its side's
//! processes and a bridge (`pdp-bridge`) to the other. `pdp-stack run FILE
//! --host plant` on the plant's computer, `--host controller` on the
//! controller's, the same file on both.
//!
//! - The plant's host: plant-proc (the clock master), noise-proc (sensor
//!   noise belongs to the sensor), the recorder, and its bridge, which
//!   listens on `hosts.plant:port`.
//! - The controller's host: its bridge first (there, the clock:
//!   controller-proc runs with `--clock pdp-bridge`), which listens on
//!   `hosts.controller:port` and connects to the plant's, then
//!   controller-proc.
//!
//! Only publish-subscribe crosses; nothing in the stack uses
//! request-response, and the launcher supervises its own host only (each
//! host's plant-side safety, the watchdog, needs nothing from the other).

use std::net::{SocketAddr, ToSocketAddrs};

use wire::cli::Failure;

use crate::check::{Process, Stack};
use crate::file::HostsSection;
use crate::placement::{Placement, Role};

/// The side of the loop a host runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Host {
    /// plant-proc, noise-proc, the recorder.
    Plant,
    /// controller-proc.
    Controller,
}

impl Host {
    /// `--host NAME`.
    pub fn parse(name: &str) -> Result<Self, Failure> {
        match name {
            "plant" => Ok(Self::Plant),
            "controller" => Ok(Self::Controller),
            _ => Err(Failure::input(format!("--host {name}: use plant or controller"))),
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Plant => "plant",
            Self::Controller => "controller",
        }
    }

    /// The roles it runs besides its bridge.
    fn runs(self, role: Role) -> bool {
        match self {
            Self::Plant => matches!(role, Role::Plant | Role::Noise | Role::Recorder),
            Self::Controller => role == Role::Controller,
        }
    }
}

/// `name:port`, resolved (the first address), or why not, naming the
/// field.
fn resolve(file: &str, field: &str, name: &str, port: u16) -> Result<SocketAddr, Failure> {
    let bad = |why: String| Failure::input(format!("{file}: {field}: {name:?}: {why}"));
    let mut found = (name, port).to_socket_addrs().map_err(|e| bad(format!("does not resolve ({e})")))?;
    found.next().ok_or_else(|| bad("does not resolve (no address)".into()))
}

/// The two hosts' bridge addresses of `hosts`.
pub fn addresses(file: &str, hosts: &HostsSection) -> Result<(SocketAddr, SocketAddr), Failure> {
    let plant = resolve(file, "hosts.plant", &hosts.plant, hosts.port)?;
    let controller = resolve(file, "hosts.controller", &hosts.controller, hosts.port)?;
    if plant == controller {
        return Err(Failure::input(format!(
            "{file}: hosts: the plant's and the controller's host are both {plant}: a stack on one host needs no [hosts]"
        )));
    }
    Ok((plant, controller))
}

/// The part of `stack` that runs on `host` (none: the whole stack, which
/// must then have no `[hosts]`).
pub fn on_host(mut stack: Stack, host: Option<Host>) -> Result<Stack, Failure> {
    let file = stack.file.path.display().to_string();
    let s = &stack.file.stack;
    let (hosts, host) = match (&s.hosts, host) {
        (None, None) => return Ok(stack),
        (None, Some(h)) => {
            return Err(Failure::input(format!(
                "--host {}: {file} has no [hosts] table (one host runs the whole stack: leave --host out)",
                h.name()
            )));
        }
        (Some(_), None) => {
            return Err(Failure::input(format!(
                "{file}: [hosts]: this stack runs on two hosts: start it on each with --host plant and --host controller"
            )));
        }
        (Some(hosts), Some(h)) => (hosts.clone(), h),
    };
    let (plant, controller) = addresses(&file, &hosts)?;
    let placement = Placement::of(&s.placement).map_err(|(field, why)| Failure::input(format!("{field}: {why}")))?;
    let mut bridge = vec![format!("--side={}", host.name()), format!("--plant={}", s.plant.file.display())];
    match host {
        Host::Plant => bridge.push(format!("--listen={plant}")),
        Host::Controller => bridge.extend([format!("--listen={controller}"), format!("--connect={plant}")]),
    }
    if hosts.added_delay_us > 0 {
        bridge.push(format!("--delay-us={}", hosts.added_delay_us));
    }
    bridge.push(format!("--domain={}", stack.domain.name()));
    if let Some(w) = &s.placement.wake_path {
        bridge.push(format!("--wake-path={w}"));
    }
    bridge.extend(placement.cpus(Role::Bridge).map(|c| format!("--cpu={c}")));
    let bridge = Process { role: Role::Bridge, args: bridge };
    let mut kept: Vec<Process> = stack.processes.into_iter().filter(|p| host.runs(p.role)).collect();
    match host {
        // After the plant: to the plant, the bridge is the controller.
        Host::Plant => kept.push(bridge),
        // First: here, the bridge is the clock.
        Host::Controller => {
            for p in &mut kept {
                p.args.push("--clock=pdp-bridge".into());
            }
            kept.insert(0, bridge);
        }
    }
    stack.processes = kept;
    Ok(stack)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_host_that_does_not_resolve_is_named_with_its_field() {
        let hosts = HostsSection {
            plant: "127.0.0.1".into(),
            controller: "nowhere.invalid".into(),
            port: 7447,
            added_delay_us: 0,
        };
        let e = addresses("s.toml", &hosts).expect_err("unresolvable");
        assert!(e.to_string().starts_with(r#"s.toml: hosts.controller: "nowhere.invalid": does not resolve ("#), "{e}");
        assert_eq!(e.exit_code(), 2);
        let same = HostsSection { controller: "127.0.0.1".into(), ..hosts.clone() };
        let e = addresses("s.toml", &same).expect_err("one host");
        assert!(e.to_string().contains("both 127.0.0.1:7447"), "{e}");
        let two = HostsSection { controller: "127.0.0.2".into(), ..hosts };
        assert_eq!(
            addresses("s.toml", &two).map(|(a, b)| (a.to_string(), b.to_string())),
            Ok(("127.0.0.1:7447".into(), "127.0.0.2:7447".into()))
        );
        assert!(Host::parse("desk").is_err_and(|e| e.to_string() == "--host desk: use plant or controller"));
    }
}
