#!/usr/bin/env bash
# Does the recorder disturb the loop? Runs the pendulum's PDP design on the
# wall clock (1 kHz) alternately without and with the recorder (to an .rrd
# file), RUNS times each, and prints the loop-latency percentiles of every
# run and their medians per setting.
#
#   scripts/bench-recorder.sh [RUNS (default 5)] [SECONDS (default 20)]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
runs=${1:-5}
secs=${2:-20}
build_stack
out=out/bench-recorder
mkdir -p "$out"
rm -f "$out"/*.json "$out"/*.rrd
for i in $(seq 1 "$runs"); do
    for rec in none save; do
        record=none; [ "$rec" = save ] && record="save:$out/run-$i.rrd"
        step "run $i, recorder: $rec"
        "$BIN/pdp-stack" run stacks/latency.toml --set run.duration_s="$secs" --set plant.initial=[0.05,0.05] \
            --set run.label="$rec" --summary "$out/$rec-$i.json" --record "$record" 2>&1 | grep -E "^(recorder|plant-proc):" >&2 || true
    done
done
python3 - "$out" <<'PY'
import glob, json, statistics, sys
out = sys.argv[1]
keys = ["p50_us", "p99_us", "p999_us", "max_us"]
for rec in ["none", "save"]:
    rows = []
    for f in sorted(glob.glob(f"{out}/{rec}-*.json")):
        s = json.load(open(f))
        lat, o = s["timing"]["loop_latency"], s["outcome"]
        rows.append([lat[k] for k in keys] + [o["deadline_misses"]])
        print(f"recorder {rec:4}  " + "  ".join(f"{k[:-3]} {v:8.1f}" for k, v in zip(keys, rows[-1])) + f"  misses {rows[-1][-1]}")
    med = [statistics.median(c) for c in zip(*rows)]
    print(f"recorder {rec:4}  MEDIAN of {len(rows)} runs: " + "  ".join(f"{k[:-3]} {v:.1f} us" for k, v in zip(keys, med)) + f"  misses {med[-1]:.0f}")
PY
