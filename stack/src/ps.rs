//! The domains on this machine: every prefix of iceoryx2's files (anything
//! under `/tmp/iceoryx2`, a `.global_mgmt` segment in `/dev/shm`; other
//! programs' shared memory is never taken for a domain) that is a domain
//! name, with its processes (alive or dead) and, for a live process, the
//! launcher it runs under.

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
    /// Whether a file of it changed in the last second.
    pub young: bool,
}

impl Found {
    /// Whether no process of the domain is alive and its files are old
    /// enough not to be a joining process's: leftovers.
    pub fn is_stale(&self) -> bool {
        self.members.iter().all(|(m, _)| !m.alive) && !self.young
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
            let files = cleanup::files_of(&domain);
            let young = !cleanup::settled(&files);
            // A domain whose nodes cannot be listed is not called stale.
            let members = nodes::members(&domain).ok()?;
            let members = members.into_iter().map(|m| (m.clone(), m.alive.then(|| parent(m.pid)).flatten())).collect();
            Some(Found { name, files: files.len(), members, young })
        })
        .collect()
}

fn collect(dir: &Path, names: &mut BTreeSet<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let iceoryx2_root = dir.starts_with("/tmp/iceoryx2");
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            collect(&entry.path(), names);
        } else if let Some((prefix, _)) = name.split_once('_')
            && (iceoryx2_root || name.ends_with(".global_mgmt"))
        {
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
