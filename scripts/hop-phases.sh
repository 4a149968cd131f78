#!/usr/bin/env bash
# Where one hop's time goes: the operating system's floor and the raw
# iceoryx2 chain on each wake path, run with raw-chain --phases, REPEATS
# times each in turn, at RATE in wall mode. Prints, per chain and relay, the
# median over the runs of each phase's median and p99 (awake: from the
# upstream's publish stamp to the wait's return; receive; send; notify; see
# bench/src/bin/raw-chain/phases.rs) and the loop latency, as a markdown
# table (also DIR/report.md); the logs stay in DIR. --publish stamps the
# report into docs/.
#
#   scripts/hop-phases.sh [--rate HZ] [--duration S] [--repeats N]
#       [--wake-paths lane,futex,fd-poll,timed-wait] [--placement none|one|split]
#       [--slices chain|kernel] [--out DIR] [--publish docs/NAME.md]
#
# --placement and --slices place every chain's processes as a stack's
# placement.preset and placement.slices place them (default one, chain).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
source scripts/lib/placement.sh
usage() { sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "hop-phases: $*" >&2; exit 2; }

invocation="scripts/hop-phases.sh $*"
rate=1000 duration=10 repeats=3 wakes=lane,futex,fd-poll,timed-wait placement=$DEFAULT_WALL_PLACEMENT slices=chain out=out/hop-phases publish=
while [ $# -gt 0 ]; do
    case "$1" in -h|--help) usage; exit 0;; esac
    [ $# -ge 2 ] || die "$1: needs a value (see --help)"
    case "$1" in
        --rate) rate=$2;; --duration) duration=$2;; --repeats) repeats=$2;;
        --wake-paths) wakes=$2;; --placement) placement=$2;; --slices) slices=$2;;
        --out) out=$2;; --publish) publish=$2;;
        *) die "unknown option $1 (see --help)";;
    esac
    shift 2
done
case "$rate" in ""|*[!0-9]*|0) die "--rate $rate: a whole rate in Hz";; esac
case "$repeats" in ""|*[!0-9]*|0) die "--repeats $repeats: a whole number >= 1";; esac
if [ -z "${PDP_BIN:-}" ]; then
    build_stack >/dev/null 2>&1 || build_stack
    PDP_BIN=$BIN
fi
why=$(placement_error "$placement" "$slices"); [ -z "$why" ] || die "$why" # pdp-stack knows the presets
why=$(wake_paths_error "$wakes"); [ -z "$why" ] || die "$why" # and the wake paths
IFS=, read -ra wake_list <<< "$wakes"
mkdir -p "$out"
rm -f "$out"/*.log
clock=$(placement_cpu "$placement" clock) relay=$(placement_cpu "$placement" relay)
forward=$(placement_slice "$placement" noise "$slices") answer=$(placement_slice "$placement" controller "$slices")
for i in $(seq "$repeats"); do
    step "repeat $i of $repeats: floor, then ${wakes//,/, } ($rate Hz, $duration s each, placement $placement)"
    "$PDP_BIN/raw-chain" ${clock:+--cpu "$clock"} floor --rate "$rate" --duration "$duration" --phases \
        ${relay:+--relay-cpu "$relay"} ${forward:+--relay-slice-us "$forward,$answer"} 2> "$out/floor-$i.log"
    for w in "${wake_list[@]}"; do
        domain="hp$$-$w-$i" pids=()
        bus=(--domain "$domain" --wake-path "$w")
        for role in answer forward; do
            slice=$([ "$role" = answer ] && echo "$answer" || echo "$forward")
            "$PDP_BIN/raw-chain" "${bus[@]}" ${relay:+--cpu "$relay"} ${slice:+--slice-us "$slice"} "$role" --phases \
                2> "$out/$w-$i.$role.log" & pids+=($!)
        done
        "$PDP_BIN/raw-chain" "${bus[@]}" ${clock:+--cpu "$clock"} source --rate "$rate" --duration "$duration" --phases \
            2> "$out/$w-$i.source.log" || { cat "$out/$w-$i.source.log" >&2; kill "${pids[@]}" 2>/dev/null; exit 1; }
        wait "${pids[@]}" || true
        "$PDP_BIN/pdp-domain" clean --domain "$domain" >/dev/null 2>&1 || true
        cat "$out/$w-$i".*.log > "$out/$w-$i.log"
    done
done
python3 scripts/lib/phases-table.py "$out" "floor,$wakes" "$repeats" "$rate Hz, $duration s x $repeats, placement $placement, slices $slices" \
    | tee "$out/report.md"
[ -z "$publish" ] || scripts/lib/publish-report.sh "$out" "$publish" "$invocation"
