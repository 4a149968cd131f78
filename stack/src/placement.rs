//! Which CPUs each process runs on (each process pins itself: `--cpu`).
//! The presets, measured in docs/latency.md:
//!
//! - `none`: wherever the scheduler puts them;
//! - `one` (the default, wall and lockstep): the loop (plant, noise,
//!   controller) on the first CPU, a strictly sequential chain whose hops
//!   never cross CPUs nor wait for an idle CPU to wake; the recorder, off
//!   the loop, on the last;
//! - `split`: the plant and the recorder on the first CPU, the relays on the
//!   second.
//!
//! And the time slice each asks the kernel for (`--slice-us`), under
//! `placement.slices`:
//!
//! - `chain` (the default): noise-proc 300 µs, controller-proc 100 µs, the
//!   recorder 500 µs, the plant and the bridge the kernel's (1.4 ms here).
//!   Under EEVDF a woken task with a shorter slice than the running one
//!   preempts it, so each process of the loop runs as soon as the one
//!   before it notifies, not after that one finishes its tick; and the
//!   recorder, waking every few milliseconds to drain, runs before the
//!   kernel's-slice work that shares its CPU (a lockstep run fills its
//!   buffers in about 20 ms);
//! - `kernel`: every process the kernel's default.

use bus::args::cpu_list;
use bus::os::allowed_cpus;

use crate::file::PlacementSection;

/// A process's part in the set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Role {
    /// plant-proc, the clock master.
    Plant,
    /// controller-proc.
    Controller,
    /// noise-proc.
    Noise,
    /// The recorder.
    Recorder,
    /// The bridge to the other host (`pdp-bridge`), on each host of a stack
    /// across two: with the loop, as a hop of it.
    Bridge,
}

impl Role {
    /// The program.
    pub fn program(self) -> &'static str {
        match self {
            Self::Plant => "plant-proc",
            Self::Controller => "controller-proc",
            Self::Noise => "noise-proc",
            Self::Recorder => "recorder",
            Self::Bridge => "pdp-bridge",
        }
    }

    /// The short name (stack files, `supervision.restart`, messages).
    pub fn name(self) -> &'static str {
        match self {
            Self::Plant => "plant",
            Self::Controller => "controller",
            Self::Noise => "noise",
            Self::Recorder => "recorder",
            Self::Bridge => "bridge",
        }
    }
}

/// The presets' names.
pub const PRESETS: [&str; 3] = ["none", "one", "split"];

/// The names of `placement.slices`.
pub const SLICES: [&str; 2] = ["chain", "kernel"];

/// The slice of `role` under `chain`, µs (`None`: the kernel's).
fn chain_slice(role: Role) -> Option<u64> {
    match role {
        Role::Noise => Some(300),
        Role::Controller => Some(100),
        Role::Recorder => Some(500),
        Role::Plant | Role::Bridge => None,
    }
}

/// The CPU list and time slice of each role.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Placement {
    cpus: [Option<String>; 5],
    slices: [Option<u64>; 5],
}

impl Placement {
    /// The placement of `[placement]`, its CPU lists checked against the
    /// CPUs this process may use; a refusal names the field.
    pub fn of(p: &PlacementSection) -> Result<Self, (&'static str, String)> {
        let allowed = allowed_cpus();
        let preset = p.preset.as_deref().unwrap_or("one");
        if !PRESETS.contains(&preset) {
            return Err(("placement.preset", format!("{preset:?}: use one of {}", PRESETS.join(", "))));
        }
        let (first, last) = (allowed.first().copied().unwrap_or(0), allowed.last().copied().unwrap_or(0));
        let preset_cpu = |role: Role| {
            let cpu = match (preset, role) {
                ("none", _) => return None,
                ("one", Role::Recorder) | ("split", Role::Controller | Role::Noise) => last,
                _ => first,
            };
            Some(cpu.to_string())
        };
        let checked = |field: &'static str, list: &Option<String>| -> Result<Option<String>, (&'static str, String)> {
            match list {
                None => Ok(None),
                Some(l) => cpu_list(l, &allowed)
                    .map(|_| Some(l.clone()))
                    .map_err(|e| (field, e.trim_start_matches("--cpu ").to_owned())),
            }
        };
        let all = checked("placement.cpus", &p.cpus)?;
        let own = [
            checked("placement.plant", &p.plant)?,
            checked("placement.controller", &p.controller)?,
            checked("placement.noise", &p.noise)?,
            checked("placement.recorder", &p.recorder)?,
            None,
        ];
        let roles = [Role::Plant, Role::Controller, Role::Noise, Role::Recorder, Role::Bridge];
        let cpus = std::array::from_fn(|i| own[i].clone().or_else(|| all.clone()).or_else(|| preset_cpu(roles[i])));
        let slices = match p.slices.as_deref().unwrap_or("chain") {
            "chain" => roles.map(chain_slice),
            "kernel" => [None; 5],
            other => return Err(("placement.slices", format!("{other:?}: use one of {}", SLICES.join(", ")))),
        };
        Ok(Self { cpus, slices })
    }

    /// The time slice `role` asks for, µs (`None`: the kernel's).
    pub fn slice_us(&self, role: Role) -> Option<u64> {
        self.slices[role as usize]
    }

    /// The CPUs of `role` (`None`: unpinned).
    pub fn cpus(&self, role: Role) -> Option<String> {
        self.cpus[role as usize].clone()
    }
}
