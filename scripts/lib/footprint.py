#!/usr/bin/env python3
"""The table of scripts/hop-footprint.sh: what each relay runs in a tick,
from the callgrind files of DIR (`--dump-instr=yes`, collected inside the
relay loop only).

    footprint.py DIR TICKS

Per relay: the instructions it ran per hop it served (the raw chain's
and the stack's relays say how many in their closing line; the floor's serve every one of
TICKS), and the code it ran on every hop: the distinct 64-byte lines and
4 KiB pages holding the instructions that ran at least once a hop (each
executable object apart), the lines a cold instruction cache fetches and
the pages a cold TLB walks for. Then the same instructions by whose code
they are: iceoryx2's crates, the project's (bus, wire, raw-chain,
noise-proc, controller-proc), Rust's
standard library (its generics inlined into a function count as that
function's crate's when they are iceoryx2's or the project's), other
crates and libc with the loader and the vDSO.
"""
import glob
import re
import sys

out, ticks = sys.argv[1], int(sys.argv[2])
COST = re.compile(r"^(0x[0-9a-f]+) \d+ (\d+)$")


OWNERS = ["iceoryx2", "project", "std", "other crates", "libc"]


def owner(obj, source, function):
    """Whose code an instruction is: by its source file (a crate from the
    registry, Rust's library, or else the project's), or, for Rust's
    library inlined into a function and code without a file, by the
    function's crate."""
    if obj and not obj.endswith(("raw-chain", "noise-proc", "controller-proc")):
        return "libc"
    crate = re.search(r"/registry/src/[^/]+/([a-z0-9_-]+)-\d+\.\d+\.\d+", source or "")
    if crate:
        return "iceoryx2" if crate.group(1).startswith("iceoryx2") else "other crates"
    if source and source.startswith("/") and not source.startswith("/rustc/"):
        return "project"
    name = (function or "").lstrip("<")
    if name.startswith("iceoryx2"):
        return "iceoryx2"
    if name.startswith(("bus::", "raw_chain::", "noise_proc::", "controller_proc::", "wire::")):
        return "project"
    return "std"


def counts(path):
    """Instructions executed at each (object, address) of a callgrind file
    (the self cost lines; a call's inclusive cost line is skipped), and
    by owner."""
    found, owners = {}, dict.fromkeys(OWNERS, 0)
    obj = source = function = None
    after_call = False
    for line in open(path):
        if line.startswith("ob="):
            obj = line[3:].strip()
        elif line.startswith("fl="):
            source = line[3:].strip()
        elif line.startswith(("fi=", "fe=")):
            source = line[3:].strip()
        elif line.startswith("fn="):
            function = line[3:].strip()
        elif line.startswith("calls="):
            after_call = True
        else:
            m = COST.match(line)
            if m:
                if not after_call:
                    key, n = (obj, int(m.group(1), 16)), int(m.group(2))
                    found[key] = found.get(key, 0) + n
                    owners[owner(obj, source, function)] += n
                after_call = False
    return found, owners


def footprint(path, hops):
    found, owners = counts(path)
    every = [key for key, n in found.items() if n >= hops]
    lines = {(obj, addr >> 6) for obj, addr in every}
    pages = {(obj, addr >> 12) for obj, addr in every}
    return sum(found.values()) / hops, len(lines), len(pages), {k: v / hops for k, v in owners.items()}


def header(path):
    """The command and the instruction total of a callgrind file."""
    text = open(path).read(4096)
    return re.search(r"^cmd: (.*)$", text, re.M).group(1), int(re.search(r"^summary: (\d+)", text, re.M).group(1))


def pid_of(log):
    m = re.search(r"^==(\d+)== Command", open(log).read(), re.M)
    return int(m.group(1))


print("\nwhat a relay runs in a tick (its relay loop under callgrind, 200 Hz, 10 s)\n")
print("| chain | relay | instructions a hop | code lines | code pages |")
print("|---|---|---|---|---|")
by_owner = []
# The floor's relays are its forked children, forward first; the source's
# own file collected nothing (it never enters the relay loop).
files = {int(path.rsplit(".", 1)[1]): header(path) for path in glob.glob(f"{out}/callgrind.*")}
floor = sorted(pid for pid, (cmd, total) in files.items() if " floor " in f"{cmd} " and total > 0)
if len(floor) != 2:
    sys.exit(f"footprint: {out}: found {len(floor)} relays of the floor, not 2")
for role, pid in zip(["forward", "answer"], floor):
    instructions, lines, pages, owners = footprint(f"{out}/callgrind.{pid}", ticks)
    print(f"| floor | {role} | {instructions:.0f} | {lines} | {pages} |")
    by_owner.append(("floor", role, owners))
for chain, role, name in [("raw", "forward", "raw-forward"), ("raw", "answer", "raw-answer"),
                          ("stack", "noise-proc", "stack-noise"), ("stack", "controller-proc", "stack-controller")]:
    log = f"{out}/{name}.callgrind.log"
    served = re.search(r": end of run: (\d+) samples in", open(log).read())
    if not served:
        sys.exit(f"footprint: {log}: no closing line (did the relay end cleanly?)")
    instructions, lines, pages, owners = footprint(f"{out}/callgrind.{pid_of(log)}", int(served.group(1)))
    print(f"| {chain} | {role} | {instructions:.0f} | {lines} | {pages} |")
    by_owner.append((chain, role, owners))

print("\nthe same instructions a hop by whose code they are\n")
print("| chain | relay | " + " | ".join(OWNERS) + " |")
print("|---|---|" + "---|" * len(OWNERS))
for chain, role, owners in by_owner:
    print(f"| {chain} | {role} | " + " | ".join(f"{owners[k]:.0f}" for k in OWNERS) + " |")
