#!/usr/bin/env python3
"""Tables of scripts/bench-latency.sh: medians over repeats of the operating
system's floor and, per wake path, the raw iceoryx2 chain and the stack at
each rate, their ratios, and lockstep throughput; also DIR/results.json.

    latency-table.py DIR RATES REPEATS WAKE_PATHS SETTING
"""
import json
import re
import statistics
import sys

out, rates, repeats = sys.argv[1], [int(r) for r in sys.argv[2].split(",")], int(sys.argv[3])
wakes, setting = sys.argv[4].split(","), sys.argv[5]
KINDS = ["floor"] + [f"{k}-{w}" for w in wakes for k in ("raw", "stack")]
KEYS = ["p50_us", "p99_us", "p999_us", "max_us"]
LATE = ["late_p50_us", "late_p99_us"]
CPU = re.compile(r"^(\S+): end of run: .* cpu ([0-9.]+) s over ([0-9.]+) s")


def relay_cpu(path):
    """{program: share of one core, %} from the closing lines in a log."""
    found = {}
    for line in open(path, errors="replace"):
        m = CPU.match(line.strip())
        if m:
            found[m.group(1)] = 100 * float(m.group(2)) / max(float(m.group(3)), 1e-9)
    return found


def figures(kind, rate, i):
    name = f"{out}/{kind}-{rate}-{i}"
    s = json.load(open(f"{name}.json"))
    lat, t = s["timing"]["loop_latency"], s["timing"]
    if kind == "floor":
        ticks, misses = s["ticks"], s["deadline_misses"]
        cpu = {"floor-source": 100 * t["usage"]["cpu_s"] / t["wall_s"]}
    elif kind.startswith("raw"):
        ticks, misses = s["ticks"], s["deadline_misses"]
        cpu = {**relay_cpu(f"{name}.forward.log"), **relay_cpu(f"{name}.answer.log")}
        cpu["raw-source"] = 100 * t["usage"]["cpu_s"] / t["wall_s"]
    else:
        ticks, misses = s["outcome"]["ticks"], s["outcome"]["deadline_misses"]
        cpu = relay_cpu(f"{name}.log")
        cpu["plant-proc"] = 100 * t["usage"]["cpu_s"] / t["wall_s"]
    row = {k: lat[k] for k in KEYS}
    # The clock's wake-up past its deadline: a tick whose wake-up and loop
    # together pass the next deadline is a miss, whatever the chain.
    row["late_p50_us"], row["late_p99_us"] = t["wake_lateness"]["p50_us"], t["wake_lateness"]["p99_us"]
    row["miss_pct"] = 100 * misses / max(ticks, 1)
    row["cpu_pct"] = cpu
    return row


def median_row(rows):
    m = {k: statistics.median(r[k] for r in rows) for k in KEYS + LATE + ["miss_pct"]}
    programs = sorted({p for r in rows for p in r["cpu_pct"]})
    m["cpu_pct"] = {p: statistics.median(r["cpu_pct"].get(p, 0.0) for r in rows) for p in programs}
    return m


results = {"setting": setting, "wake_paths": wakes, "repeats": repeats, "rates": {}, "lockstep_ticks_per_s": {}}
print(f"\nloop-closure latency, medians over {repeats} runs ({setting}); misses in % of ticks; clock late: the clock's")
print("wake-up past its deadline, p50 / p99 us (a tick is missed when that and the loop pass the next deadline); CPU in % of one core")
print(f"{'rate':>6} {'':22} {'p50 us':>8} {'p99 us':>8} {'p99.9 us':>9} {'max us':>8} {'miss %':>7} {'clock late':>13}  CPU per process")
runs = {}
for rate in rates:
    entry = {}
    for kind in KINDS:
        runs[rate, kind] = [figures(kind, rate, i) for i in range(1, repeats + 1)]
        entry[kind] = median_row(runs[rate, kind])
        entry[kind]["runs"] = [{k: r[k] for k in ("p50_us", "p99_us")} for r in runs[rate, kind]]
        e = entry[kind]
        cpu = ", ".join(f"{p} {v:.1f}" for p, v in e["cpu_pct"].items())
        late = f"{e['late_p50_us']:.1f} / {e['late_p99_us']:.1f}"
        print(
            f"{rate:>6} {kind:22} {e['p50_us']:8.1f} {e['p99_us']:8.1f} {e['p999_us']:9.1f} {e['max_us']:8.0f}"
            f" {e['miss_pct']:7.2f} {late:>13}  {cpu}"
        )
    for w in wakes:
        pairs = {"stack/floor": ("stack", "floor"), "raw/floor": ("raw", "floor"), "stack/raw": ("stack", "raw")}
        for label, (a, b) in pairs.items():
            ka, kb = (k if k == "floor" else f"{k}-{w}" for k in (a, b))
            entry[f"{label} {w}"] = r = {k: entry[ka][k] / entry[kb][k] for k in KEYS}
            print(f"{rate:>6} {label + ' ' + w:22} {r['p50_us']:8.2f} {r['p99_us']:8.2f} {r['p999_us']:9.2f} {r['max_us']:8.2f}")
    results["rates"][rate] = entry
# The runs themselves: a host that runs a whole run quicker or slower
# (at 1 and 2 kHz, near 8 or near 14 us p50) shows here, not in a median.
print("\np50 / p99 us of each run, in the order they ran (repeat 1 first)")
for rate in rates:
    for kind in KINDS:
        each = "  ".join(f"{r['p50_us']:5.1f} / {r['p99_us']:5.1f}" for r in runs[rate, kind])
        print(f"{rate:>6} {kind:22} {each}")
# The highest rate under 1%, and the highest up to which every rate is
# (a rate can hold where a lower one did not, in another minute).
for kind in KINDS:
    ok = [r for r in rates if results["rates"][r][kind]["miss_pct"] < 1.0]
    best = max(ok) if ok else None
    every = None
    for r in sorted(rates):
        if r not in ok:
            break
        every = r
    results[f"highest_rate_under_1pct_misses_{kind}"] = best
    results[f"every_rate_under_1pct_misses_up_to_{kind}"] = every
    below = f" (every rate up to {every} Hz)" if every else f" (not {min(rates)} Hz)"
    print(f"highest rate with under 1% misses, {kind}: {best if best else 'none of ' + str(rates)} Hz"
          + (below if best and every != best else ""))

print("\nlockstep throughput (ticks per second; median and all runs):")
lockstep = [("floor", "floor")]
for w in wakes:
    lockstep += [(f"raw-{w}", f"raw chain, {w}"), (f"stack-{w}", f"stack, {w}"), (f"recorder-{w}", f"stack + recorder, {w}")]
for kind, label in lockstep:
    rates_seen = []
    for i in (1, 2, 3):
        s = json.load(open(f"{out}/lockstep-{kind}-{i}.json"))
        ticks = s["ticks"] if kind.startswith(("floor", "raw")) else s["outcome"]["ticks"]
        rates_seen.append(ticks / s["timing"]["wall_s"])
    results["lockstep_ticks_per_s"][kind] = {"median": statistics.median(rates_seen), "runs": rates_seen}
    print(f"  {label:30} {statistics.median(rates_seen):8.0f}   ({', '.join(f'{v:.0f}' for v in rates_seen)})")
json.dump(results, open(f"{out}/results.json", "w"), indent=2)
print(f"\nwrote {out}/results.json")
