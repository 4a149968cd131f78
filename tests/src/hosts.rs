//! Hosts on one machine, for the tests of a stack across hosts (issue 18,
//! its item 6): each host a network and a mount namespace of its own, held
//! open by a waiting shell, with private `/dev/shm` and `/tmp/iceoryx2`
//! (iceoryx2 needs both private) and its loopback up; two hosts can be
//! joined by a veth pair. Programs run inside through `nsenter`. Dropping a
//! host kills its holder, and the namespaces, the mounts and the veth end
//! go with it (once the programs started inside have ended).

use std::ffi::OsStr;
use std::io::{BufRead, BufReader};
use std::net::Ipv4Addr;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};

/// One host.
pub struct Host {
    holder: Child,
    /// The PID of the shell inside that holds the namespaces.
    pid: i32,
}

/// Mounts the private folders, brings loopback up, says the PID, and waits
/// for its input to end: the test's end, however it ends (the test holds
/// the pipe; a test killed mid-run leaves no host behind).
const SETUP: &str = "mount --make-rprivate / && mount -t tmpfs -o size=256m tmpfs /dev/shm && \
    mkdir -p /tmp/iceoryx2 && mount -t tmpfs tmpfs /tmp/iceoryx2 && ip link set lo up && \
    echo $$ && read -r _";

impl Host {
    /// A new host, or why this machine cannot make one (no permission for
    /// namespaces, no `unshare` or `ip`): the caller skips, saying so.
    pub fn new() -> Result<Self, String> {
        let mut holder = Command::new("unshare")
            .args(["--net", "--mount", "--fork", "sh", "-c", SETUP])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("unshare: {e}"))?;
        let mut line = String::new();
        let read = BufReader::new(holder.stdout.take().expect("piped")).read_line(&mut line);
        match (read, line.trim().parse::<i32>()) {
            (Ok(_), Ok(pid)) => Ok(Self { holder, pid }),
            _ => {
                let out = holder.wait_with_output().map_err(|e| format!("unshare: {e}"))?;
                Err(format!("unshare --net --mount: {}", String::from_utf8_lossy(&out.stderr).trim()))
            }
        }
    }

    /// `program` to run inside the host.
    pub fn command(&self, program: impl AsRef<OsStr>) -> Command {
        let mut cmd = Command::new("nsenter");
        cmd.args(["--target", &self.pid.to_string(), "--net", "--mount"]).arg(program);
        cmd
    }

    /// Runs `ip ARGS` inside the host.
    pub fn ip(&self, args: &str) -> Result<(), String> {
        run(self.command("ip").args(args.split(' ')))
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        let _ = Command::new("kill").args(["-KILL", &self.pid.to_string()]).status();
        let _ = self.holder.wait();
    }
}

/// Runs `cmd`; its stderr as the error.
fn run(cmd: &mut Command) -> Result<(), String> {
    let out = cmd.output().map_err(|e| format!("{cmd:?}: {e}"))?;
    if out.status.success() { Ok(()) } else { Err(format!("{cmd:?}: {}", String::from_utf8_lossy(&out.stderr).trim())) }
}

/// A veth pair between two hosts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Joined {
    /// The first host's address.
    pub ip_a: Ipv4Addr,
    /// The second host's.
    pub ip_b: Ipv4Addr,
    /// The first host's end of the pair (`ip link set DEV down` cuts the link).
    pub dev_a: String,
}

/// Joins `a` and `b` by a veth pair of a /30 network of their own. The
/// pair's names are unique in this process (and carry its PID), so tests
/// may join hosts in parallel.
pub fn join(a: &Host, b: &Host) -> Result<Joined, String> {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let tag = format!("{:x}{n}", std::process::id());
    let (va, vb) = (format!("pdpa{tag}"), format!("pdpb{tag}"));
    run(Command::new("ip").args(["link", "add", &va, "type", "veth", "peer", "name", &vb]))?;
    for (end, host) in [(&va, a), (&vb, b)] {
        if let Err(e) = run(Command::new("ip").args(["link", "set", end, "netns", &host.pid.to_string()])) {
            let _ = run(Command::new("ip").args(["link", "del", &va]));
            return Err(e);
        }
    }
    // 10.77.x.y/30, one network per pair.
    let net = (std::process::id() % 64) * 1024 + n * 4;
    let addr = |host: u32| Ipv4Addr::new(10, 77, (net >> 8) as u8, (net & 0xff) as u8 + host as u8);
    let (ip_a, ip_b) = (addr(1), addr(2));
    for (host, end, ip) in [(a, &va, ip_a), (b, &vb, ip_b)] {
        host.ip(&format!("addr add {ip}/30 dev {end}"))?;
        host.ip(&format!("link set {end} up"))?;
    }
    Ok(Joined { ip_a, ip_b, dev_a: va })
}

/// Ends two joined hosts after a test, checking that neither kept a file
/// of `domain` in its `/dev/shm` and that the veth pair went with them.
pub fn end_hosts((a, b): (Host, Host), link: &Joined, domain: &str) {
    for host in [&a, &b] {
        let out = host.command("ls").arg("/dev/shm").output().expect("ls");
        let left = String::from_utf8_lossy(&out.stdout);
        assert!(!left.contains(domain), "a host kept {left}");
    }
    drop((a, b));
    let links = Command::new("ip").args(["-o", "link"]).output().expect("ip link");
    let links = String::from_utf8_lossy(&links.stdout);
    assert!(!links.contains(&link.dev_a), "a veth end was left: {links}");
}
