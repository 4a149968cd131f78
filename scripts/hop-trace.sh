#!/usr/bin/env bash
# One tick as the kernel saw it: the operating system's floor, the raw
# iceoryx2 chain and the stack (wall mode, the default lane wake path), each run under
# `perf record` with the scheduler's and the futex's tracepoints, REPEATS
# times in turn, at RATE. Prints, per chain, the median over the runs of the
# p50 and p99 of each segment of a tick (the kernel waking the forward, the
# forward's own work, the kernel waking the answer, the answer's work; see
# scripts/lib/trace-table.py) as a markdown table (also DIR/report.md).
# The tracepoints cost every segment about a microsecond or two, so the
# figures are the chains against each other, not their latency
# (scripts/bench-latency.sh). --publish stamps the report into docs/.
#
#   scripts/hop-trace.sh [--rate HZ] [--duration S] [--repeats N]
#       [--placement none|one|split] [--slices chain|kernel] [--out DIR]
#       [--publish docs/NAME.md]
#
# Needs perf and permission to trace (root, or kernel.perf_event_paranoid
# at -1).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
source scripts/lib/placement.sh
usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "hop-trace: $*" >&2; exit 2; }

invocation="scripts/hop-trace.sh $*"
rate=1000 duration=4 repeats=3 placement=$DEFAULT_WALL_PLACEMENT slices=chain out=out/hop-trace publish=
while [ $# -gt 0 ]; do
    case "$1" in -h|--help) usage; exit 0;; esac
    [ $# -ge 2 ] || die "$1: needs a value (see --help)"
    case "$1" in
        --rate) rate=$2;; --duration) duration=$2;; --repeats) repeats=$2;;
        --placement) placement=$2;; --slices) slices=$2;;
        --out) out=$2;; --publish) publish=$2;;
        *) die "unknown option $1 (see --help)";;
    esac
    shift 2
done
case "$rate" in ""|*[!0-9]*|0) die "--rate $rate: a whole rate in Hz";; esac
case "$repeats" in ""|*[!0-9]*|0) die "--repeats $repeats: a whole number >= 1";; esac
awk -v d="$duration" 'BEGIN { exit !(d + 0 > 0) }' || die "--duration $duration: must be a positive number of seconds"
if [ -z "${PDP_BIN:-}" ]; then
    build_stack >/dev/null 2>&1 || build_stack
    PDP_BIN=$BIN
fi
why=$(placement_error "$placement" "$slices"); [ -z "$why" ] || die "$why" # pdp-stack knows the presets
command -v perf >/dev/null || die "perf: not found (it ships with the kernel's tools: linux-tools or linux-perf)"
events=(sched:sched_switch sched:sched_waking syscalls:sys_enter_futex syscalls:sys_exit_futex
    syscalls:sys_exit_clock_nanosleep irq:irq_handler_entry irq:softirq_entry)
perf record -q -a -o /dev/null $(printf -- '-e %s ' "${events[@]}") -- true 2>/dev/null ||
    die "perf record: cannot trace ${events[*]} here (run as root, or set kernel.perf_event_paranoid to -1)"
mkdir -p "$out"
rm -f "$out"/*.txt "$out"/*.log
clock=$(placement_cpu "$placement" clock) relay=$(placement_cpu "$placement" relay)
forward=$(placement_slice "$placement" noise "$slices") answer=$(placement_slice "$placement" controller "$slices")

# traced NAME CMD...: CMD under perf record, its trace as text in NAME.txt.
traced() {
    local name=$1
    shift
    perf record -q -a -m 8M -o "$out/$name.data" $(printf -- '-e %s ' "${events[@]}") -- "$@" 2> "$out/$name.log" ||
        { tail -5 "$out/$name.log" >&2; exit 1; }
    perf script --ns -i "$out/$name.data" -F pid,time,event,trace > "$out/$name.txt" 2>> "$out/$name.log"
    rm -f "$out/$name.data"
}
# The raw chain's three processes, started as bench-latency.sh starts them.
raw_chain() {
    local domain=$1 pids=() status=0
    local bus=(--domain "$domain" --wake-path lane)
    "$PDP_BIN/raw-chain" "${bus[@]}" ${relay:+--cpu "$relay"} ${answer:+--slice-us "$answer"} answer 2>/dev/null & pids+=($!)
    "$PDP_BIN/raw-chain" "${bus[@]}" ${relay:+--cpu "$relay"} ${forward:+--slice-us "$forward"} forward 2>/dev/null & pids+=($!)
    "$PDP_BIN/raw-chain" "${bus[@]}" ${clock:+--cpu "$clock"} source --rate "$rate" --duration "$duration" || status=$?
    for _ in $(seq 50); do kill -0 "${pids[@]}" 2>/dev/null || break; sleep 0.1; done
    kill "${pids[@]}" 2>/dev/null || true
    wait "${pids[@]}" 2>/dev/null || true
    "$PDP_BIN/pdp-domain" clean --domain "$domain" >/dev/null 2>&1 || true
    return "$status"
}
export -f raw_chain
export PDP_BIN rate duration clock relay forward answer

for i in $(seq "$repeats"); do
    step "repeat $i of $repeats: floor, raw chain, stack under perf ($rate Hz, $duration s each, placement $placement)"
    traced "floor-$i" "$PDP_BIN/raw-chain" ${clock:+--cpu "$clock"} floor --rate "$rate" --duration "$duration" \
        ${relay:+--relay-cpu "$relay"} ${forward:+--relay-slice-us "$forward,$answer"}
    traced "raw-$i" bash -c 'raw_chain "$0"' "ht$$-$i"
    traced "stack-$i" "$PDP_BIN/pdp-stack" run stacks/latency.toml --set run.mode=wall --set run.rate_hz="$rate" \
        --set run.duration_s="$duration" --set placement.wake_path=lane --set placement.preset="$placement" \
        --set placement.slices="$slices" --set run.domain="ht$$-stack-$i"
done
python3 scripts/lib/trace-table.py "$out" floor,raw,stack "$repeats" \
    "$rate Hz, $duration s x $repeats, placement $placement, slices $slices, under perf" | tee "$out/report.md"
[ -z "$publish" ] || scripts/lib/publish-report.sh "$out" "$publish" "$invocation"
