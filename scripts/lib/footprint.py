#!/usr/bin/env python3
"""The table of scripts/hop-footprint.sh: what each relay runs in a tick,
from the callgrind files of DIR (`--dump-instr=yes`, counting only in a
window of the running loop, or inside the floor's relay loop).

    footprint.py DIR

Per relay: the hops it served in the window (the number of times most of
its code ran: nearly all of it runs once a hop), the instructions it ran
per hop, and the code it ran on every hop: the distinct 64-byte lines and
4 KiB pages holding the instructions that ran at least once a hop (each
executable object apart; the window may cut one hop short), the lines a
cold instruction cache fetches and the pages a cold TLB walks for. Then
the same instructions by whose code they are: iceoryx2's crates, the
project's (bus, wire, raw-chain, noise-proc, controller-proc), Rust's
standard library (its generics inlined into a function count as that
function's crate's when they are iceoryx2's or the project's), other
crates and libc with the loader and the vDSO.
"""
import glob
import re
import sys
from collections import Counter

out = sys.argv[1]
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


def footprint(path):
    found, owners = counts(path)
    # The hops: the execution count shared by the most instructions (a few
    # that run many times a hop, or once in the window, aside).
    hops = Counter(n for n in found.values() if n >= 50).most_common(1)
    if not hops:
        sys.exit(f"footprint: {path}: nothing counted in the window (did the loop run?)")
    hops = hops[0][0]
    every = [key for key, n in found.items() if n >= hops - 1]
    lines = {(obj, addr >> 6) for obj, addr in every}
    pages = {(obj, addr >> 12) for obj, addr in every}
    return hops, sum(found.values()) / hops, len(lines), len(pages), {k: v / hops for k, v in owners.items()}


def header(path):
    """The command and the instruction total of a callgrind file."""
    text = open(path).read(4096)
    return re.search(r"^cmd: (.*)$", text, re.M).group(1), int(re.search(r"^summary: (\d+)", text, re.M).group(1))


def pid_of(log):
    m = re.search(r"^==(\d+)== Command", open(log).read(), re.M)
    return int(m.group(1))


print("\nwhat a relay runs in a tick (under callgrind at 200 Hz: 10 s of the running loop; the floor, its relay loop)\n")
print("| chain | relay | hops counted | instructions a hop | code lines | code pages |")
print("|---|---|---|---|---|---|")
rows = []
# The floor's relays are its forked children, forward first (the lower
# PID); the source is the process its log names.
files = {int(path.rsplit(".", 1)[1]): header(path) for path in glob.glob(f"{out}/callgrind.*")}
source = pid_of(f"{out}/floor.callgrind.log")
floor = sorted(pid for pid, (cmd, total) in files.items() if " floor " in f"{cmd} " and pid != source)
if len(floor) != 2:
    sys.exit(f"footprint: {out}: found {len(floor)} relays of the floor, not 2")
relays = [("floor", role, pid) for role, pid in zip(["forward", "answer"], floor)]
for chain, role, name in [("raw", "forward", "raw-forward"), ("raw", "answer", "raw-answer"),
                          ("stack", "noise-proc", "stack-noise"), ("stack", "controller-proc", "stack-controller")]:
    log = f"{out}/{name}.callgrind.log"
    if not re.search(r": end of run: \d+ samples in", open(log).read()):
        sys.exit(f"footprint: {log}: no closing line (did the relay end cleanly?)")
    relays.append((chain, role, pid_of(log)))
by_owner = []
for chain, role, pid in relays:
    hops, instructions, lines, pages, owners = footprint(f"{out}/callgrind.{pid}")
    print(f"| {chain} | {role} | {hops} | {instructions:.0f} | {lines} | {pages} |")
    by_owner.append((chain, role, owners))

print("\nthe same instructions a hop by whose code they are\n")
print("| chain | relay | " + " | ".join(OWNERS) + " |")
print("|---|---|" + "---|" * len(OWNERS))
for chain, role, owners in by_owner:
    print(f"| {chain} | {role} | " + " | ".join(f"{owners[k]:.0f}" for k in OWNERS) + " |")
