#!/usr/bin/env bash
# What a relay runs in a tick: the relays of the operating system's floor,
# of the raw iceoryx2 chain (the default lane wake path) and of the stack
# (noise-proc, controller-proc on stacks/latency.toml's loop), each under
# valgrind's callgrind at 200 Hz, counting 10 s of the running loop (from
# 4 s after the clock starts: no start-up, no end; the floor's forked
# relays, which callgrind_control cannot reach, inside their relay loop).
# Prints, per relay, the hops counted, the instructions a hop and the
# distinct code lines and pages it runs on every hop
# (scripts/lib/footprint.py) as a markdown table (also DIR/report.md);
# --publish stamps it into docs/. On caches gone cold between two ticks,
# each line is a fetch and each page a walk (docs/latency.md, "Where the
# time goes"). The counts hardly move with the machine's load (a line or a
# page from run to run; now and then more where a relay allocates, after
# its output is out).
#
#   scripts/hop-footprint.sh [--out DIR] [--publish docs/NAME.md]
#
# Needs valgrind.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
usage() { sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "hop-footprint: $*" >&2; exit 2; }

invocation="scripts/hop-footprint.sh $*"
out=out/hop-footprint publish=
while [ $# -gt 0 ]; do
    case "$1" in -h|--help) usage; exit 0;; esac
    [ $# -ge 2 ] || die "$1: needs a value (see --help)"
    case "$1" in
        --out) out=$2;; --publish) publish=$2;;
        *) die "unknown option $1 (see --help)";;
    esac
    shift 2
done
command -v valgrind >/dev/null || die "valgrind: not found (its callgrind counts the instructions)"
if [ -z "${PDP_BIN:-}" ]; then
    build_stack >/dev/null 2>&1 || build_stack
    PDP_BIN=$BIN
fi
mkdir -p "$out"
rm -f "$out"/callgrind.* "$out"/*.log
rate=200 warmup=4 window=10
duration=$((warmup + window + 3)) # the clock's run: the window, then 3 s to end cleanly
# callgrind LOG COUNT CMD...: CMD under callgrind, counting in the window
# (COUNT "window": its instrumentation off until the window opens) or
# inside the function COUNT for the whole run (the floor's forked relays,
# which callgrind_control cannot reach); each forked relay writes a file
# of its own.
callgrind() {
    local log=$1 count=(--instr-atstart=no)
    [ "$2" = window ] || count=(--toggle-collect="$2")
    shift 2
    valgrind --tool=callgrind "${count[@]}" --dump-instr=yes --compress-pos=no --compress-strings=no \
        --callgrind-out-file="$out/callgrind.%p" "$@" 2> "$log"
}
# The window: every process under callgrind counts from $warmup s after its
# clock starts, for $window s (in the background, started with the clock).
count_window() {
    sleep "$warmup"
    callgrind_control --instr=on >/dev/null 2>&1
    sleep "$window"
    callgrind_control --instr=off >/dev/null 2>&1
}
# clock LOG CMD...: the chain's clock, its stderr in LOG, with the window
# beside it; when it fails, LOG is shown and the relays (pids) are stopped.
clock() {
    local log=$1 window_pid
    shift
    count_window & window_pid=$!
    "$@" 2> "$log" || { cat "$log" >&2; kill "${pids[@]}" "$window_pid" 2>/dev/null; exit 1; }
    wait "$window_pid"
}
# stop DOMAIN: the relays (pids) once they have ended, then the domain's files.
stop() {
    for _ in $(seq 300); do kill -0 "${pids[@]}" 2>/dev/null || break; sleep 0.1; done
    kill "${pids[@]}" 2>/dev/null || true
    wait "${pids[@]}" 2>/dev/null || true
    "$PDP_BIN/pdp-domain" clean --domain "$1" >/dev/null 2>&1 || true
}

step "floor under callgrind ($rate Hz, $duration s)"
callgrind "$out/floor.callgrind.log" raw_chain::floor::relay "$PDP_BIN/raw-chain" floor --rate "$rate" --duration "$duration" ||
    { tail -3 "$out/floor.callgrind.log" >&2; exit 1; }
step "raw chain's relays under callgrind ($rate Hz, counting $window s of $duration)"
domain="hf$$" pids=()
bus=(--domain "$domain" --wake-path lane)
for role in answer forward; do
    callgrind "$out/raw-$role.callgrind.log" window "$PDP_BIN/raw-chain" "${bus[@]}" "$role" & pids+=($!)
done
clock "$out/raw-source.log" "$PDP_BIN/raw-chain" "${bus[@]}" source --rate "$rate" --duration "$duration"
stop "$domain"

# The stack's relays, as stacks/latency.toml runs them (the paper's PDP on
# the cart, sensor noise), at the same rate: the noise held for one tick,
# as at 1 kHz, so noise-proc draws it ahead, off the hop.
step "the stack's relays under callgrind"
domain="hf$$-stack" pids=()
callgrind "$out/stack-controller.callgrind.log" window "$PDP_BIN/controller-proc" --domain "$domain" \
    --controller controllers/dip-cart-pdp-paper.toml --plant plants/dip-cart.toml --rate "$rate" & pids+=($!)
callgrind "$out/stack-noise.callgrind.log" window "$PDP_BIN/noise-proc" --domain "$domain" \
    --position-noise-power 1e-9 --velocity-noise-power 1e-9 --sample-time "$(awk -v r="$rate" 'BEGIN { print 1 / r }')" & pids+=($!)
clock "$out/stack-plant.log" "$PDP_BIN/plant-proc" --domain "$domain" --plant plants/dip-cart.toml --mode wall --initial 0,0 \
    --rate "$rate" --duration "$duration"
stop "$domain"

python3 scripts/lib/footprint.py "$out" | tee "$out/report.md"
rm -f "$out"/callgrind.*
[ -z "$publish" ] || scripts/lib/publish-report.sh "$out" "$publish" "$invocation"
