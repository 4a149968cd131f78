"""The soak's report (scripts/soak.sh): per-process RSS and fd counts over
time, the run's gaps, misses and trips, and a verdict on each criterion.
Usage: soak-table.py DIR LAUNCHER_STATUS RATE_HZ; writes DIR/soak.json."""

import csv
import json
import re
import sys
from pathlib import Path

GROWTH_LIMIT_KB = 1024  # RSS growth allowed after the first minute
SETTLE_S = 60.0


def main() -> int:
    out, status, rate_hz = Path(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    rows = list(csv.DictReader(open(out / "samples.csv")))
    log = (out / "stack.log").read_text()
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
    processes = {}
    for r in rows:
        processes.setdefault(r["process"], []).append((float(r["t_s"]), int(r["rss_kb"]), int(r["fds"])))
    figures = {"launcher_status": status, "processes": {}}
    print(f"\n{'process':<12} {'samples':>7} {'RSS at 1 min':>13} {'RSS at end':>11} {'growth':>9} {'fds':>9}")
    ok_rss, ok_fds, judged = True, True, True
    duration = max(s[0] for v in processes.values() for s in v)
    for name, samples in processes.items():
        # from the first minute to before the end (the last sample may catch
        # a process closing its files)
        settled = [s for s in samples if SETTLE_S <= s[0] < duration]
        judged &= len(settled) >= 2
        settled = settled or samples[-1:]
        first, last = settled[0], settled[-1]
        growth = last[1] - first[1]
        fds = sorted({s[2] for s in settled})
        ok_rss &= growth < GROWTH_LIMIT_KB
        ok_fds &= len(fds) == 1
        fd_text = str(fds[0]) if len(fds) == 1 else f"{fds[0]}..{fds[-1]}"
        print(f"{name:<12} {len(samples):>7} {first[1]:>10} kB {last[1]:>8} kB {growth:>+6} kB {fd_text:>9}")
        figures["processes"][name] = {
            "samples": len(samples),
            "rss_kb_at_settle": first[1],
            "rss_kb_at_end": last[1],
            "rss_growth_kb": growth,
            "rss_kb_max": max(s[1] for s in samples),
            "fd_counts_after_settle": fds,
            "series": samples,
        }
    outcome = summary["outcome"] if summary else {}
    gaps = {
        "plant: command sequence gaps": outcome.get("sequence_gaps"),
        "controller: sensor sequence gaps": int(m.group(1)) if (m := re.search(r"controller-proc: end of run:.*; (\d+) sequence gaps", log)) else None,
    }
    rec = re.search(r"(\d+) measurements \((\d+) missing\), (\d+) sensor samples \((\d+) missing\), (\d+) commands \((\d+) missing\)", log)
    if rec:
        gaps["recorder: measurements missing"] = int(rec.group(2))
        gaps["recorder: sensor samples missing"] = int(rec.group(4))
        gaps["recorder: commands missing"] = int(rec.group(6))
    restarts = log.count("restarted it with the same arguments")
    # Each gap at the controller names the first tick after it and its age.
    # A relay reads the newest sample of its input (a board), so a gap means
    # the relay ran a tick or more behind: a stall of the plant (a burst of
    # the ticks it missed) or of the relay itself.
    gap_lines = re.findall(r"sequence gap: the (\d+) samples before tick (\d+) never arrived; tick \d+ is ([\d.]+) ms old", log)
    period_ms = 1000.0 / rate_hz
    # A stall of the plant: it then publishes the ticks it missed in a
    # burst, fresh-stamped, faster than a relay reads them.
    catch_ups = [(int(k), int(b)) for k, b in re.findall(r"late for tick (\d+): (\d+) ticks to catch up", log)]
    def explained(tick, age_ms):
        return age_ms >= period_ms - 0.5 or any(k <= tick <= k + b + 1 for k, b in catch_ups)
    stalls = [{"lost": int(n), "tick": int(t), "age_ms": float(a), "explained": explained(int(t), float(a))}
              for n, t, a in gap_lines]
    misses, trips = outcome.get("deadline_misses"), outcome.get("watchdog_trips")
    figures.update(gaps=gaps, controller_gaps=stalls, plant_catch_ups=catch_ups, restarts=restarts, ticks=outcome.get("ticks"), deadline_misses=misses,
                   late_commands=outcome.get("late_commands"), watchdog_trips=trips,
                   safe_ticks=outcome.get("safe_ticks"), timing=summary["timing"] if summary else None)
    print()
    for k, v in gaps.items():
        print(f"{k}: {v}")
    print(f"plant stalls reported (woke >= 10 ticks late): {len(catch_ups)}")
    for g in stalls:
        print(f"  controller gap before tick {g['tick']}: {g['lost']} samples lost, the next {g['age_ms']} ms old"
              f" ({'a stall: the relay read the newest' if g['explained'] else 'a relay ran a tick behind'})")
    print(f"ticks {outcome.get('ticks')}, deadline misses {misses}, late commands {outcome.get('late_commands')}, "
          f"watchdog trips {trips} ({outcome.get('safe_ticks')} safe ticks), restarts {restarts}")
    # Every sample the controller lost is a command the recorder misses, and
    # each of its gaps is one the plant sees in the commands. A gap that no
    # stall of the plant explains is a relay running behind: reported, not
    # failed (the newest sample wins by design). (The soak restarts nothing.)
    lost = sum(g["lost"] for g in stalls)
    consistent = (len(stalls) == gaps["controller: sensor sequence gaps"] == gaps["plant: command sequence gaps"]
                  and lost == gaps.get("recorder: commands missing"))
    ok_gaps = all(v is not None for v in gaps.values()) and consistent
    if not judged:
        print(f"(memory and descriptors are judged from {SETTLE_S:.0f} s on: run longer than {SETTLE_S + 20:.0f} s)")
    verdicts = {
        f"RSS growth after the first minute < {GROWTH_LIMIT_KB} kB for every process": ok_rss and judged,
        "constant fd count for every process": ok_fds and judged,
        "every sequence gap accounted for": ok_gaps,
        "the run completed (launcher status 0)": status == 0 and bool(summary and summary.get("completed")),
    }
    figures["verdicts"] = verdicts
    print()
    for k, v in verdicts.items():
        print(f"{'PASS' if v else 'FAIL'}  {k}")
    (out / "soak.json").write_text(json.dumps(figures, indent=1) + "\n")
    return 0 if all(verdicts.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
