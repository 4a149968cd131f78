"""The report of scripts/bench-hosts.sh: per rate and controller, the run
on one host beside the run across two (round trip, misses, steady-state
RMS of each angle), the highest rate under 1% misses, and the fitted timing
models. Usage: hosts-table.py DIR RATES CONTROLLERS ADDED_DELAY_US NETWORK; writes
DIR/results.json, prints the report (Markdown)."""

import json
import sys
from pathlib import Path

WHERE = {"one": "one host (iceoryx2)", "two": "two hosts (zenoh, veth)"}
NETWORKS = {"veth": "a veth pair between two network namespaces", "loopback": "the machine's loopback (the hosts' own /dev/shm, one network)"}


def row(summary: dict) -> dict:
    o, lat = summary["outcome"], summary["timing"]["loop_latency"]
    return {
        "ticks": o["ticks"],
        "misses": o["deadline_misses"],
        "miss_pct": 100.0 * o["deadline_misses"] / max(o["ticks"], 1),
        "p50_us": lat["p50_us"],
        "p99_us": lat["p99_us"],
        "p999_us": lat["p999_us"],
        "max_us": lat["max_us"],
        "rms": [c["rms"] for c in o["coordinates"]],
        "names": [c["name"] for c in o["coordinates"]],
        "input_rms": o["input_rms"],
        "trips": o["watchdog_trips"],
    }


def main() -> int:
    out, rates, controllers, delay = Path(sys.argv[1]), sys.argv[2].split(","), sys.argv[3].split(","), int(sys.argv[4])
    network = sys.argv[5]
    WHERE["two"] = f"two hosts (zenoh, {network})"
    results = {}
    for rate in rates:
        for c in controllers:
            for where in WHERE:
                path = out / f"{where}-{c}-{rate}.json"
                if path.exists():
                    results[f"{where}-{c}-{rate}"] = row(json.loads(path.read_text())) | {
                        "rate": int(rate),
                        "controller": c,
                        "where": where,
                    }
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    added = f", {delay} us added each way" if delay else ""
    print(f"# The stack across two hosts, over {NETWORKS[network]}{added}\n")
    print("Each run on the wall clock, the pendulum from (0.05, 0.05) with sensor noise of power 1e-9; round trip:")
    print("the plant's loop latency (measurement published to command in, on the plant's clock); RMS over the")
    print("second half of the run.\n")
    names = next(iter(results.values()))["names"] if results else []
    head = " | ".join(f"RMS {n} (rad)" for n in names)
    print(f"| rate | controller | where | misses | round trip p50 / p99 / p99.9 / max (us) | {head} | trips |")
    print("|---|---|---|---|---|" + "---|" * len(names) + "---|")
    for r in results.values():
        rms = " | ".join(f"{v:.3e}" for v in r["rms"])
        print(
            f"| {r['rate']} Hz | {r['controller']} | {WHERE[r['where']]} | {r['misses']} ({r['miss_pct']:.2f}%) | "
            f"{r['p50_us']:.1f} / {r['p99_us']:.1f} / {r['p999_us']:.1f} / {r['max_us']:.1f} | {rms} | {r['trips']} |"
        )
    print("\n## The highest rate with under 1% of ticks missed\n")
    for c in controllers:
        for where, label in WHERE.items():
            ok = [r["rate"] for r in results.values() if r["controller"] == c and r["where"] == where and r["miss_pct"] < 1.0]
            print(f"- {c}, {label}: {max(ok) if ok else 'none of the rates'} Hz" + (" (of " + ", ".join(rates) + " Hz)"))
    print("\n## Across hosts against one host\n")
    for r in results.values():
        other = results.get(f"one-{r['controller']}-{r['rate']}")
        if r["where"] == "two" and other:
            ratios = ", ".join(f"{n} {a / b:.3f}" for n, a, b in zip(r["names"], r["rms"], other["rms"]))
            print(
                f"- {r['rate']} Hz, {r['controller']}: round trip p50 {r['p50_us'] / other['p50_us']:.2f}x one host's; "
                f"RMS across / one host: {ratios}"
            )
    models = sorted(out.glob("timing-*-host*.toml"))
    if models:
        print("\n## Timing models\n")
        for m in models:
            where = "one host" if "one" in m.stem else "two hosts"
            print(f"- `{m.name}`: fitted to the 1 kHz run of the first controller on {where}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
