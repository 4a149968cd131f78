#!/usr/bin/env bash
# Sensor-noise robustness of PDP against LQR (the paper's Fig. 8), measured
# through the process stack: for each noise level and seed, the paper's PDP
# design, the optimized PDP design, LQR reading a noisy velocity sensor and
# LQR differencing the noisy positions, each a full stack run
# (scripts/run-stack.sh). Then a report in DIR: report.md, results.json,
# results.csv, SVG figures (and PNGs with rsvg-convert), the linearized
# prediction beside every measured RMS, and two Rerun recordings.
#
#   scripts/bench-noise.sh [--quick] [--mode wall|lockstep] [--plant FILE]
#       [--noise-levels P1,P2,...] [--seeds N] [--duration S]
#       [--velocity-power-ratio R] [--out DIR] [--no-recordings]
#
# Defaults: wall clock (realistic timing), levels 1e-12 to 1e-5 rad^2 s,
# 5 seeds, 20 s per run, out/noise-MODE. --quick: 3 levels, 3 seeds, 5 s
# (out/noise-MODE-quick). Interrupt it at any time: running it again with
# the same flags skips every finished run.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "bench-noise: $*" >&2; exit 2; }

quick= mode=wall plant=plants/dip-cart.toml levels= seeds= duration= ratio=1 out= recordings=yes
while [ $# -gt 0 ]; do
    case "$1" in --quick|--no-recordings|-h|--help) ;; *) [ $# -ge 2 ] || die "$1: needs a value (see --help)";; esac
    case "$1" in
        --quick) quick=yes; shift;;
        --mode) mode=$2; shift 2;;
        --plant) plant=$2; shift 2;;
        --noise-levels) levels=$2; shift 2;;
        --seeds) seeds=$2; shift 2;;
        --duration) duration=$2; shift 2;;
        --velocity-power-ratio) ratio=$2; shift 2;;
        --out) out=$2; shift 2;;
        --no-recordings) recordings=; shift;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
case "$mode" in wall|lockstep) ;; *) die "--mode $mode: use wall or lockstep";; esac
if [ -n "$quick" ]; then
    levels=${levels:-1e-10,1e-8,1e-6} seeds=${seeds:-3} duration=${duration:-5} out=${out:-out/noise-$mode-quick}
fi
out=${out:-out/noise-$mode}
plan_args=("--plant=$plant" "--mode=$mode" "--out=$out" "--velocity-power-ratio=$ratio")
[ -n "$levels" ] && plan_args+=("--levels=$levels")
[ -n "$seeds" ] && plan_args+=("--seeds=$seeds")
[ -n "$duration" ] && plan_args+=("--duration=$duration")

started=$SECONDS
if [ -n "${PDP_BIN:-}" ]; then
    BIN=$PDP_BIN # the tests' own build
else
    build_stack >/dev/null 2>&1 || build_stack
    build_release -p bench >/dev/null 2>&1 || build_release -p bench
fi
plan=$("$BIN/noise-study" plan "${plan_args[@]}") || exit $?
study=$out/study.json
read -r rate run_s window rest < <(python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); g = lambda v: f"{v:g}"; print(g(s["rate_hz"]), g(s["duration_s"]), g(s["window_start_s"]), ",".join(g(v) for v in s["initial"]), g(s["levels"][len(s["levels"]) // 2]))' "$study")
rest_q=${rest% *} middle_level=${rest#* }

done_already() { [ -f "$1" ] && grep -q '"completed": true' "$1"; }
total=$(printf '%s\n' "$plan" | wc -l)
todo=0
while IFS=$'\t' read -r _ _ _ _ _ _ summary; do done_already "$summary" || todo=$((todo + 1)); done <<< "$plan"
# A run costs its duration on the wall clock (lockstep: about 10k ticks/s)
# plus about 1.5 s to start and stop the set.
per_run=$(awk -v m="$mode" -v d="$run_s" -v r="$rate" 'BEGIN { printf "%.1f", (m == "wall" ? d : d * r / 10000) + 1.5 }')
estimate=$(awk -v n="$todo" -v p="$per_run" 'BEGIN { printf "%.0f", n * p / 60 + 0.5 }')
echo "bench-noise: $total runs in $out ($((total - todo)) already done): $todo to run, about $estimate min ($per_run s each)" >&2

finished=0 spent=0
while IFS=$'\t' read -r id controller velocity power vpower seed summary; do
    done_already "$summary" && continue
    t0=$SECONDS
    status=0
    PDP_BIN="$BIN" scripts/run-stack.sh --plant "$plant" --controller "$controller" --velocity "$velocity" \
        --mode "$mode" --rate "$rate" --duration "$run_s" --window-start "$window" --initial "$rest_q" \
        --noise-power "$power" --velocity-noise-power "$vpower" --seed "$seed" \
        --label "$id" --summary "$summary.partial" --domain "bench-noise-$$" > "$out/runs/$id.log" 2>&1 || status=$?
    if [ "$status" = 130 ] || [ "$status" = 143 ]; then
        echo "bench-noise: interrupted during $id; $finished runs finished now. Run the same command again to resume." >&2
        exit 130
    fi
    if [ "$status" = 0 ] && done_already "$summary.partial"; then
        mv "$summary.partial" "$summary"
    else
        echo "bench-noise: $id failed (status $status; log $out/runs/$id.log): left for the next resume" >&2
    fi
    finished=$((finished + 1)) spent=$((spent + SECONDS - t0))
    left=$((todo - finished))
    eta=$(awk -v s="$spent" -v f="$finished" -v l="$left" 'BEGIN { printf "%d:%02d", int(s / f * l / 60), int(s / f * l) % 60 }')
    echo "[$((total - todo + finished))/$total] $id  ($((SECONDS - t0)) s; about $eta left)" >&2
done <<< "$plan"

if [ -n "$recordings" ]; then
    mkdir -p "$out/recordings"
    # Fig. 7-8 style: from the paper's initial angles, at the middle level.
    level=$middle_level
    initial=$(printf '%s' "$rest_q" | sed 's/[^,]*/0.05/g')
    for pick in pdp-paper lqr-sensor; do
        line=$(printf '%s\n' "$plan" | awk -F'\t' -v p="${pick}_" 'index($1, p) == 1 { print; exit }')
        [ -n "$line" ] || continue
        IFS=$'\t' read -r _ controller velocity _ _ _ _ <<< "$line"
        rrd="$out/recordings/${pick}_P=${level}_from_${initial//,/_}.rrd"
        [ -f "$rrd" ] && continue
        step "recording $pick at P = $level from q = ($initial)"
        PDP_BIN="$BIN" scripts/run-stack.sh --plant "$plant" --controller "$controller" --velocity "$velocity" \
            --mode "$mode" --rate "$rate" --duration "$run_s" --initial "$initial" \
            --noise-power "$level" --velocity-noise-power "$(awk -v l="$level" -v r="$ratio" 'BEGIN { print l * r }')" \
            --label "$pick, P = $level" --record "save:$rrd.partial" --domain "bench-noise-$$" > "$out/recordings/$pick.log" 2>&1 \
            && mv "$rrd.partial" "$rrd" || echo "bench-noise: recording $pick failed (log $out/recordings/$pick.log)" >&2
    done
fi

"$BIN/noise-study" report --out "$out"
if command -v rsvg-convert >/dev/null 2>&1; then
    for svg in "$out"/*.svg; do [ -f "$svg" ] && rsvg-convert -b white "$svg" -o "${svg%.svg}.png"; done
fi
echo "bench-noise: done in $((SECONDS - started)) s; open $out/report.md" >&2
