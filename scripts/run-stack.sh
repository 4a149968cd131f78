#!/usr/bin/env bash
# Runs one process set: controller-proc, noise-proc and plant-proc in one bus
# domain, and stops every one of them (by PID) when the run ends, when one of
# them fails, or on Ctrl-C. Afterwards the domain's iceoryx2 files are removed
# and checked gone. Exit status: 0 if every process succeeded; otherwise the
# first failing process's status (2 for bad input).
#
#   scripts/run-stack.sh --plant FILE --controller FILE --mode wall|lockstep \
#       --rate HZ --duration S --initial q1,q2,... [--noise-power P] \
#       [--velocity-noise-power P] [--noise-sample-time S] [--seed N] \
#       [--domain D] [--summary FILE] [--trace FILE] [--velocity sensor|difference] \
#       [--saturation U] [--label TEXT] [--rt]
#
# Binaries: $PDP_BIN if set (the tests use their own build), else the release
# build, made on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "run-stack: $*" >&2; exit 2; }

plant= controller= mode= rate= duration= initial=
noise=0 vnoise=0 sample_time= seed=1 domain="run-$$" summary= trace=
velocity=sensor saturation= label= rt=
while [ $# -gt 0 ]; do
    [ $# -ge 2 ] || case "$1" in --rt|-h|--help) ;; *) die "$1: needs a value (see --help)";; esac
    case "$1" in
        --plant) plant=$2; shift 2;;
        --controller) controller=$2; shift 2;;
        --mode) mode=$2; shift 2;;
        --rate) rate=$2; shift 2;;
        --duration) duration=$2; shift 2;;
        --initial) initial=$2; shift 2;;
        --noise-power) noise=$2; shift 2;;
        --velocity-noise-power) vnoise=$2; shift 2;;
        --noise-sample-time) sample_time=$2; shift 2;;
        --seed) seed=$2; shift 2;;
        --domain) domain=$2; shift 2;;
        --summary) summary=$2; shift 2;;
        --trace) trace=$2; shift 2;;
        --velocity) velocity=$2; shift 2;;
        --saturation) saturation=$2; shift 2;;
        --label) label=$2; shift 2;;
        --rt) rt=--rt; shift;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
for v in plant controller mode rate duration initial; do
    [ -n "${!v}" ] || die "--$v is required (see --help)"
done
case "$domain" in
    *[!A-Za-z0-9-]*|-*|"") die "--domain \"$domain\": use letters, digits and '-' (no '/', '.', '_')";;
esac
[ -z "$sample_time" ] && sample_time=$(awk -v r="$rate" 'BEGIN { if (r > 0) printf "%.9g", 1 / r; else print 0.001 }')

if [ -z "${PDP_BIN:-}" ]; then
    source scripts/lib/env.sh
    for b in plant-proc noise-proc controller-proc pdp-domain; do
        [ -x "$BIN/$b" ] || { build_release -p plant-proc -p noise-proc -p controller-proc -p wire --features wire/bus; break; }
    done
    PDP_BIN=$BIN
fi

declare -A pid_of=()
names=()

stop_all() {
    for n in "${names[@]}"; do
        kill -TERM "${pid_of[$n]}" 2>/dev/null || true
    done
}
on_signal() { echo "run-stack: interrupted: stopping the set" >&2; interrupted=1; stop_all; }
interrupted=0
trap on_signal INT TERM

start() { # name, command...
    local name=$1; shift
    "$@" &
    pid_of[$name]=$!
    names+=("$name")
}

common=(--domain "$domain")
start controller "$PDP_BIN/controller-proc" --controller "$controller" --plant "$plant" --rate "$rate" \
    --velocity "$velocity" ${saturation:+--saturation "$saturation"} "${common[@]}"
start noise "$PDP_BIN/noise-proc" --position-noise-power "$noise" --velocity-noise-power "$vnoise" \
    --sample-time "$sample_time" --seed "$seed" "${common[@]}"
start plant "$PDP_BIN/plant-proc" --plant "$plant" --rate "$rate" --duration "$duration" --mode "$mode" \
    --initial="$initial" ${summary:+--summary "$summary"} ${trace:+--trace "$trace"} \
    ${label:+--label "$label"} $rt "${common[@]}"
echo "run-stack: domain $domain: controller ${pid_of[controller]}, noise ${pid_of[noise]}, plant ${pid_of[plant]}" >&2

# Reap in the order they end; the first failure stops the rest. (bash's
# `wait -n PID...` loses jobs that ended meanwhile, so check every 0.1 s.)
status=0
declare -A done_=()
while [ ${#done_[@]} -lt ${#names[@]} ]; do
    for n in "${names[@]}"; do
        [ -z "${done_[$n]:-}" ] || continue
        kill -0 "${pid_of[$n]}" 2>/dev/null && continue
        set +e
        wait "${pid_of[$n]}"
        rc=$?
        set -e
        done_[$n]=$rc
        if [ "$rc" -ne 0 ] && [ "$status" -eq 0 ]; then
            status=$rc
            [ "$interrupted" = 1 ] || echo "run-stack: $n failed (status $rc): stopping the set" >&2
            stop_all
        fi
    done
    [ ${#done_[@]} -eq ${#names[@]} ] || sleep 0.1
done
trap - INT TERM

if ! "$PDP_BIN/pdp-domain" clean --domain "$domain"; then
    [ "$status" -ne 0 ] || status=1
fi
if [ "$interrupted" = 1 ] && [ "$status" -eq 0 ]; then status=130; fi
exit "$status"
