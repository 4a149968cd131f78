//! The process graph of a stack: the processes, and the services between
//! them with their rates and payloads, as text or as Graphviz DOT.

use std::fmt::Write as _;

use bus::message::{PlantEvent, command_bytes, state_bytes};
use bus::port::{COMMAND, EVENTS, MEASUREMENT, SENSOR};

use crate::check::Stack;
use crate::placement::Role;

/// One service: who publishes, who subscribes, what and how often.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Service {
    /// The iceoryx2 service name.
    pub name: &'static str,
    /// The payload type and its size in bytes (for this stack's plant).
    pub payload: (&'static str, usize),
    /// How often a sample is published.
    pub rate: String,
    /// The publisher.
    pub from: Role,
    /// The subscribers.
    pub to: Vec<Role>,
}

/// The services of `stack`.
pub fn services(stack: &Stack) -> Vec<Service> {
    let rate = format!("{} Hz", stack.file.stack.run.rate_hz);
    let rec = |mut to: Vec<Role>| {
        if stack.records() {
            to.push(Role::Recorder);
        }
        to
    };
    let state = ("StateSample", state_bytes(stack.coordinates.len()));
    let mut list = vec![
        Service {
            name: MEASUREMENT.name,
            payload: state,
            rate: rate.clone(),
            from: Role::Plant,
            to: rec(vec![Role::Noise]),
        },
        Service {
            name: SENSOR.name,
            payload: state,
            rate: rate.clone(),
            from: Role::Noise,
            to: rec(vec![Role::Controller]),
        },
        Service {
            name: COMMAND.name,
            payload: ("Command", command_bytes(stack.inputs)),
            rate,
            from: Role::Controller,
            to: rec(vec![Role::Plant]),
        },
    ];
    if stack.records() {
        let payload = ("PlantEvent", size_of::<PlantEvent>());
        list.push(Service {
            name: EVENTS.name,
            payload,
            rate: "on events".into(),
            from: Role::Plant,
            to: vec![Role::Recorder],
        });
    }
    on_this_host(stack, list)
}

/// On one host of a stack across two, the services as this host sees
/// them: the other host's processes are its bridge; a service between two
/// of them is not here at all.
fn on_this_host(stack: &Stack, list: Vec<Service>) -> Vec<Service> {
    if stack.process(Role::Bridge).is_none() {
        return list;
    }
    let here = |r: &Role| stack.process(*r).is_some();
    let local = |r: Role| if here(&r) { r } else { Role::Bridge };
    list.into_iter()
        .filter(|v| here(&v.from) || v.to.iter().any(here))
        .map(|mut v| {
            let from = local(v.from);
            v.to = v.to.iter().copied().filter(|r| here(r) || from != Role::Bridge).map(local).collect();
            v.to.dedup();
            Service { from, ..v }
        })
        .filter(|v| !v.to.is_empty())
        .collect()
}

/// A process's line: its program, CPUs and what it runs.
fn describe(stack: &Stack, role: Role) -> String {
    let s = &stack.file.stack;
    let cpu = |args: &[String]| {
        let cpus =
            args.iter().find_map(|a| a.strip_prefix("--cpu=")).map_or("any CPU".to_owned(), |c| format!("CPU {c}"));
        match args.iter().find_map(|a| a.strip_prefix("--slice-us=")) {
            Some(us) => format!("{cpus}, slice {us} us"),
            None => cpus,
        }
    };
    let process = stack.process(role).expect("a planned role");
    let what = match role {
        Role::Plant => format!(
            "{}, {} coordinates ({}), {}; {} mode, {} s; watchdog {} ticks{}",
            s.plant.file.display(),
            stack.coordinates.len(),
            names(&stack.coordinates),
            count(stack.inputs, "input"),
            s.run.mode.name(),
            s.run.duration_s,
            s.plant.watchdog_ticks,
            if s.placement.rt { "; SCHED_FIFO" } else { "" }
        ),
        Role::Controller => format!(
            "{}{}",
            s.controller.file.display(),
            stack.taps.map_or(String::new(), |n| format!(", delay line of {n} ticks"))
        ),
        Role::Noise => format!(
            "position power {}, velocity power {}, seed {}",
            s.noise.position_power, s.noise.velocity_power, s.noise.seed
        ),
        Role::Recorder => s.output.record.clone().unwrap_or_default(),
        Role::Bridge => {
            let arg = |flag: &str| process.args.iter().find_map(|a| a.strip_prefix(flag)).unwrap_or("-");
            let connect = process.args.iter().find_map(|a| a.strip_prefix("--connect="));
            format!(
                "{} side: listens on {}{}",
                arg("--side="),
                arg("--listen="),
                connect.map_or(String::new(), |c| format!(", connects to {c}"))
            )
        }
    };
    format!("{:<16} {:<22} {what}", role.program(), cpu(&process.args))
}

/// `n thing` or `n things`.
pub fn count(n: usize, thing: &str) -> String {
    format!("{n} {thing}{}", if n == 1 { "" } else { "s" })
}

/// The coordinates' names, the middle left out of a long list.
fn names(all: &[String]) -> String {
    match all {
        [first, second, .., last] if all.len() > 6 => format!("{first}, {second}, ..., {last}"),
        _ => all.join(", "),
    }
}

/// The graph as text.
pub fn text(stack: &Stack) -> String {
    let s = &stack.file.stack;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "stack {} (domain {}, {} at {} Hz, wake path {})",
        stack.file.path.display(),
        stack.domain.name(),
        s.run.mode.name(),
        s.run.rate_hz,
        clap::ValueEnum::to_possible_value(&stack.domain.wake_path())
            .map_or(String::new(), |v| v.get_name().to_owned())
    );
    out.push_str("processes (in start order):\n");
    for p in &stack.processes {
        let _ = writeln!(out, "  {}", describe(stack, p.role));
    }
    out.push_str("services:\n");
    for v in services(stack) {
        let to: Vec<&str> = v.to.iter().map(|r| r.program()).collect();
        let _ = writeln!(
            out,
            "  {:<24} {:<16} -> {:<36} {} ({} B), {}",
            v.name,
            v.from.program(),
            to.join(", "),
            v.payload.0,
            v.payload.1,
            v.rate
        );
    }
    out
}

/// The graph as Graphviz DOT (`pdp-stack graph FILE --dot | dot -Tsvg`).
pub fn dot(stack: &Stack) -> String {
    let mut out = format!("digraph \"{}\" {{\n  rankdir=LR;\n  node [shape=box];\n", stack.domain.name());
    for p in &stack.processes {
        let _ = writeln!(out, "  \"{}\";", p.role.program());
    }
    for v in services(stack) {
        for to in &v.to {
            let _ = writeln!(
                out,
                "  \"{}\" -> \"{}\" [label=\"{}\\n{} ({} B), {}\"];",
                v.from.program(),
                to.program(),
                v.name,
                v.payload.0,
                v.payload.1,
                v.rate
            );
        }
    }
    out.push_str("}\n");
    out
}
