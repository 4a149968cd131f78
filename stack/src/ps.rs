//! The domains on this machine: every iceoryx2 file prefix under
//! `/dev/shm` and `/tmp/iceoryx2` that is a domain name, with its processes
//! (alive or dead) and, for a live process, the launcher it runs under.

use std::collections::BTreeSet;
use std::path::Path;

use bus::{Domain, cleanup, nodes};

/// One domain found on this machine.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Found {
    /// The domain.
    pub name: String,
    /// How many iceoryx2 files it has.
    pub files: usize,
    /// Its processes: the node's name, PID, whether alive, and the parent's
    /// PID and program name.
    pub members: Vec<(nodes::Member, Option<(i32, String)>)>,
}

impl Found {
    /// Whether no process of the domain is alive (its files are leftovers).
    pub fn is_stale(&self) -> bool {
        self.members.iter().all(|(m, _)| !m.alive)
    }
}

/// Every domain with files on this machine, by name.
pub fn domains() -> Vec<Found> {
    let mut names = BTreeSet::<String>::new();
    for root in ["/dev/shm", "/tmp/iceoryx2"] {
        collect(Path::new(root), &mut names);
    }
    names
        .into_iter()
        .filter_map(|name| {
            let domain = Domain::new(&name).ok()?;
            let files = cleanup::files_of(&domain).len();
            let members = nodes::members(&domain).unwrap_or_default();
            let members = members.into_iter().map(|m| (m.clone(), m.alive.then(|| parent(m.pid)).flatten())).collect();
            Some(Found { name, files, members })
        })
        .collect()
}

fn collect(dir: &Path, names: &mut BTreeSet<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            collect(&entry.path(), names);
        } else if let Some((prefix, _)) = entry.file_name().to_string_lossy().split_once('_') {
            names.insert(prefix.to_owned());
        }
    }
}

/// The parent of `pid`: its PID and program name.
fn parent(pid: i32) -> Option<(i32, String)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // pid (comm) state ppid ...: the name may hold spaces and parentheses.
    let ppid: i32 = stat.rsplit_once(')')?.1.split_whitespace().nth(1)?.parse().ok()?;
    let comm = std::fs::read_to_string(format!("/proc/{ppid}/comm")).ok()?;
    Some((ppid, comm.trim().to_owned()))
}

/// The listing `pdp-stack ps` prints.
pub fn listing(found: &[Found]) -> String {
    if found.is_empty() {
        return "no domain on this machine\n".to_owned();
    }
    let mut out = String::new();
    for d in found {
        let alive = d.members.iter().filter(|(m, _)| m.alive).count();
        let state = if d.is_stale() { ": left by a run that ended (pdp-stack ps --clean removes it)" } else { "" };
        out.push_str(&format!("domain {}: {alive} processes alive, {} files{state}\n", d.name, d.files));
        for (m, parent) in &d.members {
            let under = parent.as_ref().map_or(String::new(), |(pid, name)| format!(", under {name} (pid {pid})"));
            out.push_str(&format!(
                "  {:<16} pid {:<8} {}{under}\n",
                m.name,
                m.pid,
                if m.alive { "alive" } else { "dead" }
            ));
        }
    }
    out
}
