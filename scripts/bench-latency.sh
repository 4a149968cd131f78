#!/usr/bin/env bash
# Loop latency, jitter and rate of the stack against the raw iceoryx2 chain
# and the operating system's floor, in one invocation: at each rate, in
# turn, the floor (raw-chain floor: three processes woken in turn by futexes
# in shared memory, no iceoryx2), then for each wake path the raw three-hop
# chain (raw-chain: the stack's messages, topics and wake-ups, no control
# work) and the full stack in wall mode (the paper's PDP on the pendulum,
# sensor noise 1e-9), REPEATS times each. Prints p50, p99, p99.9 and max
# loop-closure latency, deadline misses, the clock's wake-up lateness (its
# timer's, the same for every chain: with the loop, what a miss is made
# of) and CPU per process (medians over the repeats), the ratios stack /
# floor, raw / floor and stack / raw per wake path, then lockstep
# throughput (ticks per second) of the floor and, per wake path, the raw
# chain and the stack without and with the recorder.
# Results also in DIR/results.json and DIR/report.md; --publish stamps the
# report into docs/.
#
#   scripts/bench-latency.sh [--rates 1000,2000,5000,10000] [--duration S]
#       [--repeats N] [--wake-paths lane,futex,fd-poll,timed-wait]
#       [--placement none|one|split] [--slices chain|kernel] [--rt]
#       [--out DIR] [--publish docs/NAME.md]
#
# --wake-paths: the event concepts and waits to compare (src: bus::wake;
# default lane, the stack's, against futex, the one before it). --repeats:
# default 5 (at 1 and 2 kHz a run's p50 comes out near 8 or near 14 us
# with the host, whole runs at a time, for every chain alike: a median of
# 5 is steadier than one of 3). --placement puts every run's processes on
# CPUs (scripts/lib/placement.sh; default: the stack's defaults, one CPU);
# --slices gives the processes of all three chains the time slices of a
# stack's placement.slices by role (default chain: the relays ask for
# shorter slices, so each runs as soon as it is woken); --rt asks for
# SCHED_FIFO and mlockall.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
source scripts/lib/placement.sh
usage() { sed -n '2,32p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "bench-latency: $*" >&2; exit 2; }

invocation="scripts/bench-latency.sh $*"
rates=1000,2000,5000,10000 duration=10 repeats=5 placement= slices=chain wakes=lane,futex rt= out=out/bench-latency publish=
while [ $# -gt 0 ]; do
    case "$1" in --rt|-h|--help) ;; *) [ $# -ge 2 ] || die "$1: needs a value (see --help)";; esac
    case "$1" in
        --rates) rates=$2; shift 2;;
        --duration) duration=$2; shift 2;;
        --repeats) repeats=$2; shift 2;;
        --wake-paths) wakes=$2; shift 2;;
        --placement) placement=$2; shift 2;;
        --slices) slices=$2; shift 2;;
        --rt) rt=--rt; shift;;
        --out) out=$2; shift 2;;
        --publish) publish=$2; shift 2;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
case "$rates" in ""|*[!0-9,]*|,*|*,|*,,*) die "--rates $rates: whole rates in Hz, comma-separated";; esac
case "$repeats" in ""|*[!0-9]*|0) die "--repeats $repeats: a whole number >= 1";; esac
awk -v d="$duration" 'BEGIN { exit !(d + 0 > 0) }' || die "--duration $duration: must be a positive number of seconds"
wall_place=${placement:-$DEFAULT_WALL_PLACEMENT} lockstep_place=${placement:-$DEFAULT_LOCKSTEP_PLACEMENT}

if [ -z "${PDP_BIN:-}" ]; then
    build_stack >/dev/null 2>&1 || build_stack
    PDP_BIN=$BIN
fi
why=$(placement_error "${placement:-none}" "$slices"); [ -z "$why" ] || die "$why" # pdp-stack knows the presets
why=$(wake_paths_error "$wakes"); [ -z "$why" ] || die "$why" # and the wake paths
IFS=, read -ra wake_list <<< "$wakes"
mkdir -p "$out"
rm -f "$out"/*.json "$out"/*.log "$out"/*.rrd

runs_done=0 # names each run's bus domain
# --cpu and --slice-us of ROLE (plant, noise, controller) under placement
# $1 (empty: unpinned, the kernel's slice).
cpu() {
    local c s
    c=$(placement_cpu "$1" "$2") s=$(placement_slice "$1" "$2" "$slices")
    echo "${c:+--cpu $c} ${s:+--slice-us $s}"
}

# The raw chain: answer and forward first (each creates its input before its
# output), then the source, which waits for both; all stopped by PID.
raw() { # raw NAME WAKE PACE RATE SECONDS PLACEMENT
    local name=$1 domain="bl$$-$((++runs_done))" pids=() status=0
    local bus=(--domain "$domain" --wake-path "$2")
    "$PDP_BIN/raw-chain" "${bus[@]}" $(cpu "$6" controller) answer 2> "$out/$name.answer.log" & pids+=($!)
    "$PDP_BIN/raw-chain" "${bus[@]}" $(cpu "$6" noise) forward 2> "$out/$name.forward.log" & pids+=($!)
    "$PDP_BIN/raw-chain" "${bus[@]}" $(cpu "$6" plant) source --pace "$3" --rate "$4" --duration "$5" $rt \
        --summary "$out/$name.json" 2> "$out/$name.source.log" || status=$?
    for _ in $(seq 50); do kill -0 "${pids[@]}" 2>/dev/null || break; sleep 0.1; done
    kill "${pids[@]}" 2>/dev/null || true
    wait "${pids[@]}" 2>/dev/null || true
    "$PDP_BIN/pdp-domain" clean --domain "$domain" >/dev/null 2>&1 || true
    [ "$status" = 0 ] || { cat "$out/$name.source.log" >&2; exit 1; }
}
floor() { # floor NAME PACE RATE SECONDS PLACEMENT
    local relay forward answer
    relay=$(placement_cpu "$5" relay) forward=$(placement_slice "$5" noise "$slices") answer=$(placement_slice "$5" controller "$slices")
    "$PDP_BIN/raw-chain" $(cpu "$5" plant) floor --pace "$2" --rate "$3" --duration "$4" $rt ${relay:+--relay-cpu "$relay"} \
        ${forward:+--relay-slice-us "$forward,$answer"} \
        --summary "$out/$1.json" 2> "$out/$1.source.log" || { cat "$out/$1.source.log" >&2; exit 1; }
}
stack() { # stack NAME WAKE MODE RATE SECONDS RECORD PLACEMENT
    "$PDP_BIN/pdp-stack" run stacks/latency.toml --set run.mode="$3" --set run.rate_hz="$4" --set run.duration_s="$5" \
        ${rt:+--set placement.rt=true} --record "$6" --summary "$out/$1.json" --set placement.wake_path="$2" \
        --set placement.preset="$7" --set placement.slices="$slices" --set run.domain="bl$$-$((++runs_done))" > "$out/$1.log" 2>&1 || { tail -5 "$out/$1.log" >&2; exit 1; }
}

IFS=, read -ra rate_list <<< "$rates"
nw=${#wake_list[@]}
runs=$(( ${#rate_list[@]} * repeats * (1 + 2 * nw) + 3 * (1 + 3 * nw) ))
echo "bench-latency: ${#rate_list[@]} rates x $repeats repeats x (floor, then raw and stack per wake path: $wakes) of $duration s, then lockstep; placement wall $wall_place, lockstep $lockstep_place, slices $slices${rt:+, --rt}: $runs runs, about $(awk -v n="$runs" -v d="$duration" 'BEGIN { printf "%.0f", n * (d + 1.5) / 60 + 0.5 }') min" >&2
for rate in "${rate_list[@]}"; do
    for i in $(seq "$repeats"); do
        step "$rate Hz, repeat $i: floor, then raw chain and stack per wake path ($wakes)"
        floor "floor-$rate-$i" wall "$rate" "$duration" "$wall_place"
        for w in "${wake_list[@]}"; do
            raw "raw-$w-$rate-$i" "$w" wall "$rate" "$duration" "$wall_place"
            stack "stack-$w-$rate-$i" "$w" wall "$rate" "$duration" none "$wall_place"
        done
    done
done
step "lockstep throughput: floor, then per wake path raw chain, stack, stack with the recorder (3 each, 1 kHz ticks, $duration s of simulated time)"
for i in 1 2 3; do
    floor "lockstep-floor-$i" lockstep 1000 "$duration" "$lockstep_place"
    for w in "${wake_list[@]}"; do
        raw "lockstep-raw-$w-$i" "$w" lockstep 1000 "$duration" "$lockstep_place"
        stack "lockstep-stack-$w-$i" "$w" lockstep 1000 "$duration" none "$lockstep_place"
        stack "lockstep-recorder-$w-$i" "$w" lockstep 1000 "$duration" "save:$out/lockstep-recorder-$w-$i.rrd" "$lockstep_place"
    done
done
{
    echo '```'
    python3 scripts/lib/latency-table.py "$out" "$rates" "$repeats" "$wakes" \
        "wall placement $wall_place, lockstep placement $lockstep_place, slices $slices${rt:+, rt}"
    echo '```'
} > "$out/report.md"
sed '/^```$/d' "$out/report.md"
[ -z "$publish" ] || scripts/lib/publish-report.sh "$out" "$publish" "$invocation"
