//! Hosts on one machine (issue 18, item 6): two hosts, each a network and a
//! mount namespace with its own `/dev/shm`, joined by a veth pair. They
//! reach each other over it, and a stack in each, in domains of the same
//! name, runs as on two computers: neither sees the other's shared memory,
//! and the machine's own `/dev/shm` holds none of it. Skipped, saying why,
//! where the machine does not allow namespaces. Everything made is gone
//! afterwards: the hosts' processes, the veth pair, the files.

use std::process::Stdio;

use stack_tests::hosts::{Host, end_hosts, join};
use stack_tests::reference::root;
use stack_tests::stack::{assert_nothing_left, bin_dir, exclusive};

/// Two hosts, or why not.
fn two_hosts() -> Result<(Host, Host), String> {
    Ok((Host::new()?, Host::new()?))
}

#[test]
fn two_hosts_reach_each_other_and_keep_their_shared_memory_apart() {
    let _one = exclusive();
    let (a, b) = match two_hosts() {
        Ok(hosts) => hosts,
        Err(why) => return println!("skipped: hosts on one machine need network namespaces ({why})"),
    };
    let link = join(&a, &b).expect("a veth pair between the hosts");
    let (ip_a, ip_b) = (link.ip_a, link.ip_b);

    // b echoes what a sends it, over the veth pair.
    let server = format!(
        "import socket; s = socket.socket(); s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1); \
         s.bind(('{ip_b}', 7777)); s.listen(); s.settimeout(10); c, peer = s.accept(); \
         c.sendall(c.recv(64) + b' from ' + peer[0].encode()); c.close()"
    );
    let echo = b.command("python3").args(["-c", &server]).stdout(Stdio::piped()).spawn().expect("python3 in b");
    let client = format!(
        "import socket, time\nfor _ in range(100):\n    try:\n        s = socket.create_connection(('{ip_b}', 7777), timeout=2); break\n    except OSError: time.sleep(0.02)\ns.sendall(b'hello'); print(s.recv(64).decode())"
    );
    let out = a.command("python3").args(["-c", &client]).output().expect("python3 in a");
    assert!(echo.wait_with_output().expect("echo").status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), format!("hello from {ip_a}"));

    // A stack in each host, in domains of the same name, at the same time.
    let domain = format!("t{}-hosts", std::process::id());
    let stack = |host: &Host| {
        // Absolute: nsenter enters the host's working folder too.
        let file = root().join("stacks/cart-pdp.toml");
        host.command(bin_dir().join("pdp-stack"))
            .arg("run")
            .arg(file)
            .args(["--set", "run.mode=lockstep", "--set", "run.duration_s=2", "--set", "output.window_start_s=1"])
            .args(["--set", &format!("run.domain={domain}")])
            .env("PDP_BIN", bin_dir())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("pdp-stack in a host")
    };
    let runs = [stack(&a), stack(&b)];
    for run in runs {
        let out = run.wait_with_output().expect("pdp-stack");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success() && err.contains("2000 of 2000 ticks"), "{err}");
    }
    assert_nothing_left(&domain); // the machine's own /dev/shm never had them
    end_hosts((a, b), &link, &domain);
}
