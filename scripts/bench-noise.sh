#!/usr/bin/env bash
# Sensor-noise robustness of PDP against LQR and the position-only
# estimators (the paper's Fig. 8), measured through the process stack under
# timings from ideal to this machine's wall clock: for each timing, noise
# level and seed, every controller found in controllers/ (the paper's PDP,
# the fastest and the noise-optimal PDP, LQR on a velocity sensor as noisy
# as the angles and 100 times noisier, LQR differencing the angles, LQR on
# a filtered derivative, LQG), each a full stack run (pdp-stack run
# stacks/noise-point.toml with the point's fields set).
# The wall runs record their timing traces; a timing model is fitted to
# them; the replays and synthetic timings run in lockstep. Then a report in
# DIR: report.md (the verdict per timing and level, the crossover in the
# miss probability, which part of the timing does it), results.json,
# results.csv, SVG figures (PNGs with rsvg-convert), and Rerun recordings of
# a wall run beside its replay.
#
#   scripts/bench-noise.sh [--quick] [--plant FILE] [--levels P1,P2,...]
#       [--timings T1,T2,...] [--timing-level P] [--timing-model FILE]
#       [--contenders ID,...] [--seeds N] [--duration S] [--out DIR]
#       [--no-recordings] [--publish docs/NAME.md]
#
# Timings: wall, ideal, replay, model:SCALE[:no-jitter|:no-misses|:no-stalls|
# :no-lost], misses:P, each optionally @LEVEL (see `noise-study plan --help`).
# Defaults: the full study (about 2.5 h here): levels 1e-12 to 1e-5 on the
# wall clock and ideal, 5 seeds, 20 s per run; at 1e-8 the replays, this
# machine's timing at 0.5, 1, 2 and 5 times and without each ingredient; at
# 1e-10 random misses from 1e-5 to 1e-2. --quick (at most 6 min): levels
# 1e-10 and 1e-8, 2 seeds, 5 s. Interrupt it at any time: running it again
# with the same flags skips every finished run. --publish copies the
# report and its figures into docs/, stamped with the date, the commit and
# this command.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
usage() { sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "bench-noise: $*" >&2; exit 2; }

invocation="scripts/bench-noise.sh $*"
quick= publish= plant=plants/dip-cart.toml levels= timings= timing_level= model= contenders= seeds= duration= out= recordings=yes
while [ $# -gt 0 ]; do
    case "$1" in --quick|--no-recordings|-h|--help) ;; *) [ $# -ge 2 ] || die "$1: needs a value (see --help)";; esac
    case "$1" in
        --quick) quick=yes; shift;;
        --plant) plant=$2; shift 2;;
        --levels) levels=$2; shift 2;;
        --timings) timings=$2; shift 2;;
        --timing-level) timing_level=$2; shift 2;;
        --timing-model) model=$2; shift 2;;
        --contenders) contenders=$2; shift 2;;
        --seeds) seeds=$2; shift 2;;
        --duration) duration=$2; shift 2;;
        --out) out=$2; shift 2;;
        --no-recordings) recordings=; shift;;
        --publish) publish=$2; shift 2;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
misses=misses:1e-5@1e-10,misses:3e-5@1e-10,misses:1e-4@1e-10,misses:3e-4@1e-10,misses:1e-3@1e-10,misses:3e-3@1e-10,misses:1e-2@1e-10
if [ -n "$quick" ]; then
    levels=${levels:-1e-10,1e-8} seeds=${seeds:-2} duration=${duration:-5} out=${out:-out/noise-quick}
    timings=${timings:-wall@1e-8,ideal,replay@1e-8,model:1@1e-8,model:2@1e-8,misses:1e-5@1e-10,misses:1e-4@1e-10,misses:3e-4@1e-10,misses:1e-3@1e-10,misses:3e-3@1e-10,misses:1e-2@1e-10}
fi
ablations=model:1:no-jitter@1e-8,model:1:no-misses@1e-8,model:1:no-stalls@1e-8,model:1:no-lost@1e-8
timings=${timings:-wall,ideal,replay@1e-8,model:0.5@1e-8,model:1@1e-8,model:2@1e-8,model:5@1e-8,$ablations,$misses}
out=${out:-out/noise}
plan_args=("--plant=$plant" "--out=$out" "--timings=$timings")
[ -n "$levels" ] && plan_args+=("--levels=$levels")
[ -n "$timing_level" ] && plan_args+=("--timing-level=$timing_level")
[ -n "$model" ] && plan_args+=("--timing-model=$model")
[ -n "$contenders" ] && plan_args+=("--contenders=$contenders")
[ -n "$seeds" ] && plan_args+=("--seeds=$seeds")
[ -n "$duration" ] && plan_args+=("--duration=$duration")

started=$SECONDS
if [ -n "${PDP_BIN:-}" ]; then
    BIN=$PDP_BIN # the tests' own build
else
    build_stack >/dev/null 2>&1 || build_stack
fi
plan=$("$BIN/noise-study" plan "${plan_args[@]}") || exit $?
study=$out/study.json
read -r rate run_s window initial < <(python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); g = lambda v: f"{v:g}"; print(g(s["rate_hz"]), g(s["duration_s"]), g(s["window_start_s"]), ",".join(g(v) for v in s["initial"]))' "$study")
# The fields every point shares (stacks/noise-point.toml holds the rest).
point=(--set plant.file="$plant" --set run.rate_hz="$rate" --set run.duration_s="$run_s"
    --set output.window_start_s="$window" --set plant.initial="[$initial]")

done_already() { [ -f "$1" ] && grep -q '"completed": true' "$1"; }
# A wall run costs its duration plus about 1 s to start and stop the set;
# lockstep about 13k ticks/s plus 0.2 s.
cost() { awk -v m="$1" -v d="$run_s" -v r="$rate" 'BEGIN { print (m == "wall" ? d + 1 : d * r / 13000 + 0.2) }'; }
total=$(printf '%s\n' "$plan" | wc -l)
todo=0 estimate=0
while IFS=$'\t' read -r _ _ _ _ _ _ summary mode _ _; do
    done_already "$summary" && continue
    todo=$((todo + 1))
    estimate=$(awk -v e="$estimate" -v c="$(cost "$mode")" 'BEGIN { print e + c }')
done <<< "$plan"
echo "bench-noise: $total runs in $out ($((total - todo)) already done): $todo to run, about $(awk -v e="$estimate" 'BEGIN { printf "%.0f", e / 60 + 0.5 }') min" >&2

finished=0 t_start=$SECONDS expected_done=0
run_one() { # id controller velocity power vpower seed summary mode timing_out replay
    local id=$1 controller=$2 velocity=$3 power=$4 vpower=$5 seed=$6 summary=$7 mode=$8 timing_out=$9 replay=${10}
    local extra=() status=0 t0=$SECONDS
    [ "$timing_out" = - ] || extra+=(--set output.timing_trace="$timing_out.partial")
    [ "$replay" = - ] || extra+=(--set run.replay="$replay")
    "$BIN/pdp-stack" run stacks/noise-point.toml "${point[@]}" --set controller.file="$controller" \
        --set controller.velocity="$velocity" --set run.mode="$mode" --set noise.position_power="$power" \
        --set noise.velocity_power="$vpower" --set noise.seed="$seed" "${extra[@]}" \
        --set run.label="$id" --summary "$summary.partial" --set run.domain="bench-noise-$$" > "$out/runs/$id.log" 2>&1 || status=$?
    if [ "$status" = 130 ] || [ "$status" = 143 ]; then
        echo "bench-noise: interrupted during $id; $finished runs finished now. Run the same command again to resume." >&2
        exit 130
    fi
    if [ "$status" = 0 ] && done_already "$summary.partial"; then
        [ "$timing_out" = - ] || mv "$timing_out.partial" "$timing_out"
        mv "$summary.partial" "$summary"
    else
        echo "bench-noise: $id failed (status $status; log $out/runs/$id.log): left for the next resume" >&2
    fi
    finished=$((finished + 1))
    expected_done=$(awk -v e="$expected_done" -v c="$(cost "$mode")" 'BEGIN { print e + c }')
    local left
    left=$(awk -v s="$((SECONDS - t_start))" -v d="$expected_done" -v t="$estimate" 'BEGIN { printf "%.1f", (t - d) * (s > 0 ? s / d : 1) / 60 }')
    echo "[$((total - todo + finished))/$total] $id  ($((SECONDS - t0)) s; about $left min left)" >&2
}
# The wall runs first: the replays need their traces, the model their timing.
while IFS=$'\t' read -r -a f; do
    [ "${f[7]}" = wall ] && ! done_already "${f[6]}" && run_one "${f[@]}"
done <<< "$plan"
"$BIN/noise-study" timing --out "$out" >&2
while IFS=$'\t' read -r -a f; do
    [ "${f[7]}" != wall ] && ! done_already "${f[6]}" && run_one "${f[@]}"
done <<< "$plan"

if [ -n "$recordings" ]; then
    # A wall run beside its replay, for the paper's PDP and the differenced
    # LQR, from the paper's initial angles at the first level.
    mkdir -p "$out/recordings"
    level=$(printf '%s\n' "$plan" | awk -F'\t' '$8 == "wall" { print $4; exit }')
    start=$(printf '%s' "$initial" | sed 's/[^,]*/0.05/g')
    for pick in pdp-paper lqr-difference; do
        line=$(printf '%s\n' "$plan" | awk -F'\t' -v p="_${pick}_" '$8 == "wall" && index($1, p) { print; exit }')
        [ -n "$line" ] || continue
        IFS=$'\t' read -r -a f <<< "$line"
        base="$out/recordings/${pick}_P=${level}"
        [ -f "${base}_replay.rrd" ] && continue
        step "recording $pick on the wall clock at P = $level from q = ($start), then its replay"
        common=(stacks/noise-point.toml "${point[@]}" --set controller.file="${f[1]}" --set controller.velocity="${f[2]}"
            --set plant.initial="[$start]" --set noise.position_power="$level" --set noise.velocity_power="${f[4]}"
            --set noise.seed=1 --set run.domain="bench-noise-$$")
        "$BIN/pdp-stack" run "${common[@]}" --set run.mode=wall --set output.timing_trace="${base}_wall.timing" \
            --set run.label="$pick, P = $level, wall clock" --record "save:${base}_wall.rrd" > "${base}_wall.log" 2>&1 \
            && "$BIN/pdp-stack" run "${common[@]}" --set run.mode=replay --set run.replay="${base}_wall.timing" \
                --set run.label="$pick, P = $level, wall replayed" --record "save:${base}_replay.rrd" > "${base}_replay.log" 2>&1 \
            || echo "bench-noise: recording $pick failed (logs ${base}_*.log)" >&2
    done
fi

"$BIN/noise-study" report --out "$out"
if command -v rsvg-convert >/dev/null 2>&1; then
    for svg in "$out"/*.svg; do [ -f "$svg" ] && rsvg-convert -b white "$svg" -o "${svg%.svg}.png"; done
fi
# The verdict on the terminal (the report's first section, up to the next).
awk '/^## Verdict/ { on = 1 } on && /^## / && !/^## Verdict/ { exit } on' "$out/report.md"
[ -z "$publish" ] || scripts/lib/publish-report.sh "$out" "$publish" "$invocation"
echo "bench-noise: done in $((SECONDS - started)) s; open $out/report.md" >&2
