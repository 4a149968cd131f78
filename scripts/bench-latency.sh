#!/usr/bin/env bash
# Loop latency, jitter and rate of the stack against the raw iceoryx2 chain
# and the operating system's floor, in one invocation: at each rate, in
# turn, the floor (raw-chain floor: three processes woken in turn by futexes
# in shared memory, no iceoryx2), the raw three-hop chain (raw-chain: the
# stack's messages, topics and wake-ups, no control work) and the full stack
# in wall mode (the paper's PDP on the pendulum, sensor noise 1e-9), REPEATS
# times each. Prints p50, p99, p99.9 and max loop-closure latency, deadline
# misses and CPU per process (medians over the repeats), the ratios stack /
# floor, raw / floor and stack / raw, then lockstep throughput (ticks per
# second) of the floor, the raw chain and the stack without and with the
# recorder. Results also in DIR/results.json.
#
#   scripts/bench-latency.sh [--rates 1000,2000,5000,10000] [--duration S]
#       [--repeats N] [--pin CPUS|none] [--rt] [--out DIR]
#
# --pin CPUS runs every process on those CPUs (taskset -c: a strictly
# sequential chain on one CPU can beat spreading it over two); --rt asks
# for SCHED_FIFO and mlockall.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
usage() { sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "bench-latency: $*" >&2; exit 2; }

rates=1000,2000,5000,10000 duration=10 repeats=3 pin=none rt= out=out/bench-latency
while [ $# -gt 0 ]; do
    case "$1" in --rt|-h|--help) ;; *) [ $# -ge 2 ] || die "$1: needs a value (see --help)";; esac
    case "$1" in
        --rates) rates=$2; shift 2;;
        --duration) duration=$2; shift 2;;
        --repeats) repeats=$2; shift 2;;
        --pin) pin=$2; shift 2;;
        --rt) rt=--rt; shift;;
        --out) out=$2; shift 2;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
case "$rates" in ""|*[!0-9,]*|,*|*,|*,,*) die "--rates $rates: whole rates in Hz, comma-separated";; esac
case "$repeats" in ""|*[!0-9]*|0) die "--repeats $repeats: a whole number >= 1";; esac
awk -v d="$duration" 'BEGIN { exit !(d + 0 > 0) }' || die "--duration $duration: must be a positive number of seconds"
case "$pin" in
    none) place=();;
    *[!0-9,-]*|"") die "--pin $pin: a CPU list for taskset -c (0, 1, 0-1) or none";;
    *) place=(taskset -c "$pin");;
esac

if [ -z "${PDP_BIN:-}" ]; then
    build_stack >/dev/null 2>&1 || build_stack
    PDP_BIN=$BIN
fi
mkdir -p "$out"
rm -f "$out"/*.json "$out"/*.log "$out"/*.rrd

# The raw chain: answer and forward first (each creates its input before its
# output), then the source, which waits for both; all stopped by PID.
raw() { # raw NAME PACE RATE SECONDS
    local name=$1 domain="bl$$-$1" pids=() status=0
    "${place[@]}" "$PDP_BIN/raw-chain" --domain "$domain" answer 2> "$out/$name.answer.log" & pids+=($!)
    "${place[@]}" "$PDP_BIN/raw-chain" --domain "$domain" forward 2> "$out/$name.forward.log" & pids+=($!)
    "${place[@]}" "$PDP_BIN/raw-chain" --domain "$domain" source --pace "$2" --rate "$3" --duration "$4" $rt \
        --summary "$out/$name.json" 2> "$out/$name.source.log" || status=$?
    for _ in $(seq 50); do kill -0 "${pids[@]}" 2>/dev/null || break; sleep 0.1; done
    kill "${pids[@]}" 2>/dev/null || true
    wait "${pids[@]}" 2>/dev/null || true
    "$PDP_BIN/pdp-domain" clean --domain "$domain" >/dev/null 2>&1 || true
    [ "$status" = 0 ] || { cat "$out/$name.source.log" >&2; exit 1; }
}
floor() { # floor NAME PACE RATE SECONDS
    "${place[@]}" "$PDP_BIN/raw-chain" floor --pace "$2" --rate "$3" --duration "$4" $rt \
        --summary "$out/$1.json" 2> "$out/$1.source.log" || { cat "$out/$1.source.log" >&2; exit 1; }
}
stack() { # stack NAME MODE RATE SECONDS RECORD
    PDP_BIN="$PDP_BIN" "${place[@]}" scripts/run-stack.sh --plant plants/dip-cart.toml \
        --controller controllers/dip-cart-pdp-paper.toml --mode "$2" --rate "$3" --duration "$4" --initial 0,0 \
        --noise-power 1e-9 --velocity-noise-power 1e-9 $rt --record "$5" --summary "$out/$1.json" \
        --domain "bl$$-$1" > "$out/$1.log" 2>&1 || { tail -5 "$out/$1.log" >&2; exit 1; }
}

IFS=, read -ra rate_list <<< "$rates"
runs=$(( ${#rate_list[@]} * repeats * 3 + 12 ))
echo "bench-latency: ${#rate_list[@]} rates x $repeats repeats x (floor, raw, stack) of $duration s, then 12 lockstep runs; pin $pin${rt:+, --rt}: $runs runs, about $(awk -v n="$runs" -v d="$duration" 'BEGIN { printf "%.0f", n * (d + 1.5) / 60 + 0.5 }') min" >&2
for rate in "${rate_list[@]}"; do
    for i in $(seq "$repeats"); do
        step "$rate Hz, repeat $i: floor, raw chain, then stack"
        floor "floor-$rate-$i" wall "$rate" "$duration"
        raw "raw-$rate-$i" wall "$rate" "$duration"
        stack "stack-$rate-$i" wall "$rate" "$duration" none
    done
done
step "lockstep throughput: floor, raw chain, stack, stack with the recorder (3 each, 1 kHz ticks, $duration s of simulated time)"
for i in 1 2 3; do
    floor "lockstep-floor-$i" lockstep 1000 "$duration"
    raw "lockstep-raw-$i" lockstep 1000 "$duration"
    stack "lockstep-stack-$i" lockstep 1000 "$duration" none
    stack "lockstep-recorder-$i" lockstep 1000 "$duration" "save:$out/lockstep-recorder-$i.rrd"
done
python3 scripts/lib/latency-table.py "$out" "$rates" "$repeats" "$pin${rt:+ rt}"
