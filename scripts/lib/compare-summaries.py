#!/usr/bin/env python3
"""Prints plant-proc run summaries side by side: one column per run."""
import json
import sys


def rows(s):
    o, t = s["outcome"], s["timing"]
    lat, wake = t["loop_latency"], t["wake_lateness"]
    out = [
        ("mode", s["mode"]),
        ("ticks", f'{o["ticks"]} of {s["ticks_planned"]}'),
        ("steady-state window, s", f'{o["window_s"][0]:g} to {o["window_s"][1]:g}'),
    ]
    for c in o["coordinates"]:
        out.append((f'{c["name"]} rms', f'{c["rms"]:.3e}'))
        out.append((f'{c["name"]} peak', f'{c["peak"]:.3e}'))
    for i, u in enumerate(o["input_rms"]):
        out.append((f"u{i} rms", f"{u:.3e}"))
    out += [
        ("final max|q|", f'{o["final_max_abs_q"]:.3e}'),
        ("deadline misses", str(o["deadline_misses"])),
        ("late commands", str(o["late_commands"])),
        ("sequence gaps", str(o["sequence_gaps"])),
        ("loop latency p50/p99 us", f'{lat["p50_us"]:.0f} / {lat["p99_us"]:.0f}'),
        ("loop latency p99.9/max us", f'{lat["p999_us"]:.0f} / {lat["max_us"]:.0f}'),
        ("plant wake lateness p50/p99 us", f'{wake["p50_us"]:.0f} / {wake["p99_us"]:.0f}'),
        ("plant cpu, s", f'{t["usage"]["cpu_s"]:.2f} over {t["wall_s"]:.2f}'),
    ]
    return out


def main(paths):
    runs = [json.load(open(p)) for p in paths]
    tables = [rows(r) for r in runs]
    labels = [r.get("label", p) for r, p in zip(runs, paths)]
    width = max(len(k) for k, _ in tables[0])
    cols = [max(len(l), *(len(v) for _, v in t)) for l, t in zip(labels, tables)]
    print(" " * width + "  " + "  ".join(l.rjust(c) for l, c in zip(labels, cols)))
    for i, (key, _) in enumerate(tables[0]):
        print(key.ljust(width) + "  " + "  ".join(t[i][1].rjust(c) for t, c in zip(tables, cols)))


if __name__ == "__main__":
    main(sys.argv[1:])
