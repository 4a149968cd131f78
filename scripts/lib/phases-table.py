#!/usr/bin/env python3
"""The table of scripts/hop-phases.sh: per chain and relay, the median over
the runs of each phase's median and p99, and of the loop latency.

    phases-table.py DIR CHAINS REPEATS SETTING
"""
import re
import statistics
import sys

out, chains, repeats, setting = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3]), sys.argv[4]
PHASE = re.compile(r"(\w+) ([0-9.]+) / ([0-9.]+)")
LINE = re.compile(r"^(\S+): phases \(median / p99 us, (\d+) hops\): (.*)$")
LOOP = re.compile(r"latency p50 ([0-9.]+) us, p99 ([0-9.]+) us")

print(f"\none hop taken apart ({setting}); us, median over runs of each run's median / p99\n")
print("| chain | process | awake | receive | send | notify | loop p50 / p99 |")
print("|---|---|---|---|---|---|---|")
for chain in chains:
    runs = {}
    loops = []
    for i in range(1, repeats + 1):
        for line in open(f"{out}/{chain}-{i}.log", errors="replace"):
            line = line.strip()
            m = LINE.match(line)
            if m:
                who = m.group(1).split("-", 1)[1]
                for name, p50, p99 in PHASE.findall(m.group(3)):
                    runs.setdefault(who, {}).setdefault(name, []).append((float(p50), float(p99)))
            m = LOOP.search(line)
            if m and "ticks in" in line:
                loops.append((float(m.group(1)), float(m.group(2))))
    loop = f"{statistics.median(p for p, _ in loops):.1f} / {statistics.median(q for _, q in loops):.1f}"
    for who in ["source", "forward", "answer"]:
        if who not in runs:
            continue
        cells = []
        for phase in ["awake", "receive", "send", "notify"]:
            v = runs[who].get(phase)
            cells.append(f"{statistics.median(a for a, _ in v):.2f} / {statistics.median(b for _, b in v):.2f}" if v else "")
        print(f"| {chain} | {who} | {' | '.join(cells)} | {loop if who == 'forward' else ''} |")
