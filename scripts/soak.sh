#!/usr/bin/env bash
# Soak: the stack with the recorder (streaming to an .rrd without a footer,
# --record stream:FILE, so that its memory is flat) on the wall clock at
# 1 kHz for 10 minutes: the paper's PDP on the pendulum with sensor noise.
# Every INTERVAL seconds it samples each process's resident memory (VmRSS)
# and open file descriptors from /proc; at the end it prints, per process,
# the RSS after the first minute and at the end, the growth between them, the
# fd counts seen, and the run's sequence gaps, misses and watchdog trips
# (from the summary and the processes' closing lines), with a verdict on
# each criterion: RSS growth after the first minute under 1 MB, a constant
# fd count (both judged from the second minute on, so the run must be
# longer than that), and no sequence gap that a stall of the plant or an
# overflowing input does not explain.
# Samples in DIR/samples.csv, figures in DIR/soak.json; --publish DOC.md
# writes the table to docs/ under a stamp (date, commit, machine).
#
#   scripts/soak.sh [--duration S] [--interval S] [--rate HZ] [--noise-power P] [--out DIR] [--publish DOC.md]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "soak: $*" >&2; exit 2; }

duration=600 interval=10 rate=1000 noise=1e-9 out=out/soak publish=
while [ $# -gt 0 ]; do
    case "$1" in -h|--help) ;; *) [ $# -ge 2 ] || die "$1: needs a value (see --help)";; esac
    case "$1" in
        --duration) duration=$2; shift 2;;
        --interval) interval=$2; shift 2;;
        --rate) rate=$2; shift 2;;
        --noise-power) noise=$2; shift 2;;
        --out) out=$2; shift 2;;
        --publish) publish=$2; shift 2;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
positive() { awk -v x="$1" 'BEGIN { exit !(x ~ /^[0-9.e+-]+$/ && x + 0 > 0) }'; }
positive "$duration" || die "--duration $duration: a number of seconds > 0"
case "$interval" in ""|*[!0-9]*|0) die "--interval $interval: a whole number of seconds >= 1";; esac
positive "$noise" || [ "$noise" = 0 ] || die "--noise-power $noise: a number >= 0"
case "$rate" in ""|*[!0-9]*|0) die "--rate $rate: a whole number of Hz";; esac

if [ -z "${PDP_BIN:-}" ]; then
    build_stack >/dev/null 2>&1 || build_stack
    PDP_BIN=$BIN
fi
mkdir -p "$out"
rm -f "$out/samples.csv" "$out/soak.json" "$out/soak.rrd" "$out/summary.json" "$out/stack.log"
domain="soak-$$"
echo "soak: $duration s at $rate Hz with the recorder, sampling every $interval s; output in $out" >&2

"$PDP_BIN/pdp-stack" run stacks/latency.toml --set run.rate_hz="$rate" --set run.duration_s="$duration" \
    --set plant.initial=[0.05,0.05] --set noise.position_power="$noise" --set noise.velocity_power=0 \
    --set run.domain="$domain" --summary "$out/summary.json" --record "stream:$out/soak.rrd" 2> "$out/stack.log" &
launcher=$!
# The launcher stops its set on SIGTERM; stop it whenever this script ends early.
stop_launcher() { kill -TERM "$launcher" 2>/dev/null || true; wait "$launcher" 2>/dev/null || true; }
trap 'stop_launcher; exit 130' INT TERM
trap stop_launcher EXIT

# The set's PIDs, from the launcher's line (it prints it once all started).
pids=
for _ in $(seq 100); do
    pids=$(sed -n "s/^pdp-stack: domain $domain: //p" "$out/stack.log")
    [ -n "$pids" ] && break
    sleep 0.1
done
[ -n "$pids" ] || { cat "$out/stack.log" >&2; die "the stack did not start"; }
echo "soak: $pids" >&2

echo "t_s,process,pid,rss_kb,fds" > "$out/samples.csv"
start=$(date +%s.%N)
next=0
while kill -0 "$launcher" 2>/dev/null; do
    now=$(awk -v s="$start" -v n="$(date +%s.%N)" 'BEGIN { printf "%.1f", n - s }')
    IFS=, read -ra entries <<< "$pids"
    for entry in "${entries[@]}"; do
        read -r name pid <<< "$entry"
        rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null) || continue
        fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 2>/dev/null | wc -l)
        [ -n "$rss" ] && echo "$now,$name,$pid,$rss,$fds" >> "$out/samples.csv"
    done
    next=$((next + interval))
    left=$(awk -v s="$start" -v n="$(date +%s.%N)" -v x="$next" 'BEGIN { d = s + x - n; print (d > 0 ? d : 0) }')
    if [ $((next % 60)) -lt "$interval" ]; then
        echo "soak: $next s of $duration" >&2
    fi
    sleep "$left" || true
done
set +e
wait "$launcher"
status=$?
set -e
trap - INT TERM EXIT
python3 scripts/lib/soak-table.py "$out" "$status" "$rate" | tee "$out/table.txt"
if [ -n "$publish" ]; then
    { echo "# Soak: $duration s at $rate Hz with the recorder streaming"; echo; echo '```'; cat "$out/table.txt"; echo '```'; } > "$out/report.md"
    scripts/lib/publish-report.sh "$out" "$publish" "scripts/soak.sh --duration $duration --rate $rate --publish $publish"
fi
