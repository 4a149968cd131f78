#!/usr/bin/env python3
"""The table of scripts/hop-trace.sh: one tick of each chain as the kernel
saw it, from `perf script --ns -F pid,time,event,trace` of each run.

    trace-table.py DIR CHAINS REPEATS SETTING

The chain's processes are found in the trace, not named: the clock is the
process that sleeps in clock_nanosleep most often, the forward the process
its FUTEX_WAKE wakes most often, the answer the one the forward's wakes.
A tick, from the clock's FUTEX_WAKE that wakes the forward (t0):

- forward woken: t0 to the forward's futex wait returning (t1), the
  kernel's wake-up, the switch and the return to user space;
- forward runs: t1 to the forward's FUTEX_WAKE of the answer (t2), its
  user-space work (wait's return path, receive, step, send, notify);
- answer woken: t2 to the answer's wait returning (t3);
- answer runs: t3 to the answer's next FUTEX_WAKE (its work up to the
  command's stamp, then its send and notify);
- to the answer: t0 to t3.

Prints, per chain, the median over the runs of each segment's p50 and p99
(us), and the share of ticks in which an interrupt or another task took the
CPU from a process of the chain.
"""
import re
import statistics
import sys
from collections import Counter

out, chains, repeats, setting = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3]), sys.argv[4]
EVENT = re.compile(r"^\s*(\d+)\s+([0-9.]+):\s+(\S+):\s*(.*)$")
WAKE = 1  # FUTEX_WAKE, without FUTEX_PRIVATE_FLAG (the chains' words are shared)
SEGMENTS = [
    ("forward woken", "t0", "t1"),
    ("forward runs", "t1", "t2"),
    ("answer woken", "t2", "t3"),
    ("answer runs", "t3", "t4"),
    ("to the answer", "t0", "t3"),
]


def events(path):
    """(pid, time in us, event, fields) of a `perf script` text."""
    for line in open(path, errors="replace"):
        m = EVENT.match(line)
        if m:
            yield int(m.group(1)), float(m.group(2)) * 1e6, m.group(3), m.group(4)


def futex_op(fields):
    m = re.search(r"op: (0x[0-9a-f]+)", fields)
    return int(m.group(1), 16) & 0x7F if m else None


def roles(evs):
    """The clock, forward and answer PIDs: who sleeps on the clock, and who
    each one's FUTEX_WAKE wakes most often."""
    sleeps = Counter(pid for pid, _, e, _ in evs if e == "syscalls:sys_exit_clock_nanosleep")
    woken_by = {}
    in_wake = {}
    for pid, _, e, f in evs:
        if e == "syscalls:sys_enter_futex":
            in_wake[pid] = futex_op(f) == WAKE
        elif e == "syscalls:sys_exit_futex":
            in_wake[pid] = False
        elif e == "sched:sched_waking" and in_wake.get(pid):
            wakee = re.search(r"\bpid=(\d+)", f)
            if wakee:
                woken_by.setdefault(pid, Counter())[int(wakee.group(1))] += 1
    if not sleeps:
        sys.exit("trace-table: no clock_nanosleep in the trace (is the run in it?)")
    clock = sleeps.most_common(1)[0][0]
    forward = woken_by.get(clock, Counter()).most_common(1)
    answer = woken_by.get(forward[0][0], Counter()).most_common(1) if forward else []
    if not forward or not answer:
        sys.exit("trace-table: no chain of three processes woken in turn in the trace")
    return clock, forward[0][0], answer[0][0]


def ticks(evs, clock, forward, answer):
    """Each tick's moments t0..t4 and whether anything else took the CPU."""
    chain = {clock, forward, answer}
    done, tick, in_wake = [], None, {}
    for pid, t, e, f in evs:
        if e == "syscalls:sys_enter_futex":
            in_wake[pid] = (futex_op(f) == WAKE, t)
            if tick and pid == answer and "t3" in tick and "t4" not in tick and in_wake[pid][0]:
                tick["t4"] = t
                done.append(tick)
                tick = None
        elif e == "syscalls:sys_exit_futex":
            if tick and pid == forward and "t0" in tick and "t1" not in tick:
                tick["t1"] = t
            elif tick and pid == answer and "t2" in tick and "t3" not in tick:
                tick["t3"] = t
            in_wake[pid] = (False, t)
        elif e == "sched:sched_waking":
            waking, since = in_wake.get(pid, (False, t))
            wakee = re.search(r"\bpid=(\d+)", f)
            wakee = int(wakee.group(1)) if wakee else None
            if waking and pid == clock and wakee == forward:
                tick = {"t0": since, "taken": False}
            elif waking and tick and pid == forward and wakee == answer and "t1" in tick and "t2" not in tick:
                tick["t2"] = since
        elif tick and pid in chain and e in ("irq:irq_handler_entry", "irq:softirq_entry"):
            tick["taken"] = True
        elif tick and e == "sched:sched_switch":
            m = re.search(r"prev_pid=(\d+).*next_pid=(\d+)", f)
            if m and int(m.group(1)) in chain and int(m.group(2)) not in chain | {0}:
                tick["taken"] = True
    return done


def quantile(values, q):
    values = sorted(values)
    return values[round((len(values) - 1) * q)]


print(f"\none tick as the kernel saw it ({setting}); us, median over runs of each run's p50 / p99\n")
print("| chain | ticks | " + " | ".join(name for name, _, _ in SEGMENTS) + " | CPU taken |")
print("|---|---|" + "---|" * len(SEGMENTS) + "---|")
for chain in chains:
    per_run, counts, taken = {name: [] for name, _, _ in SEGMENTS}, [], []
    for i in range(1, repeats + 1):
        evs = list(events(f"{out}/{chain}-{i}.txt"))
        found = ticks(evs, *roles(evs))
        if not found:
            sys.exit(f"trace-table: {chain}-{i}: no whole tick in the trace")
        counts.append(len(found))
        taken.append(100.0 * sum(t["taken"] for t in found) / len(found))
        for name, a, b in SEGMENTS:
            span = [t[b] - t[a] for t in found]
            per_run[name].append((quantile(span, 0.5), quantile(span, 0.99)))
    cells = []
    for name, _, _ in SEGMENTS:
        p50 = statistics.median(r[0] for r in per_run[name])
        p99 = statistics.median(r[1] for r in per_run[name])
        cells.append(f"{p50:.2f} / {p99:.2f}")
    print(f"| {chain} | {int(statistics.median(counts))} | " + " | ".join(cells) + f" | {statistics.median(taken):.1f}% |")
