#!/usr/bin/env bash
# The stack across two hosts, measured on this machine: two network and
# mount namespaces (each with its own /dev/shm), joined by a veth pair,
# stand in for the plant's computer and the controller's. For each rate and
# controller, a wall run on one host, then the same run across the two
# (pdp-stack run FILE --host plant in the one, --host controller in the
# other; the bridges carry the sensor samples and the commands over zenoh,
# TCP). Each run: the round trip as the plant sees it (measurement out,
# command in: the loop latency) p50 / p99 / max, the deadline misses, and
# the steady-state RMS of each angle; every run's timing trace, and a timing
# model fitted to the 1 kHz PDP run of each transport (for
# `scripts/bench-noise.sh --timing-model`, the verdict under that timing;
# --publish puts them beside the report).
#
#   scripts/bench-hosts.sh [--rates 100,1000,2000,5000] [--duration S]
#       [--controllers pdp,lqr] [--network veth|loopback]
#       [--added-delay-us US] [--out DIR] [--publish docs/NAME.md]
#
# --network loopback: the two hosts keep their own /dev/shm but share the
# machine's network, the bridges on 127.0.0.1 and 127.0.0.2.
#
# Defaults: those rates, 60 s per run, both controllers (stacks/cart-pdp.toml
# and stacks/cart-lqr.toml), no added delay: 16 runs, about 17 min. Needs
# root (namespaces, a veth pair); everything made is removed on exit.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
usage() { sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "bench-hosts: $*" >&2; exit 2; }

invocation="scripts/bench-hosts.sh $*"
rates=100,1000,2000,5000 duration=60 controllers=pdp,lqr delay=0 out=out/bench-hosts publish= network=veth
while [ $# -gt 0 ]; do
    case "$1" in
        --rates|--duration|--controllers|--added-delay-us|--out|--publish|--network)
            [ $# -ge 2 ] || die "$1: needs a value";;&
        --rates) rates=$2; shift 2;;
        --duration) duration=$2; shift 2;;
        --controllers) controllers=$2; shift 2;;
        --added-delay-us) delay=$2; shift 2;;
        --out) out=$2; shift 2;;
        --network) network=$2; shift 2;;
        --publish) publish=$2; shift 2;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
[[ "$rates" =~ ^[0-9]+(,[0-9]+)*$ ]] || die "--rates $rates: whole numbers of Hz, comma-separated"
[[ "$duration" =~ ^[0-9]+(\.[0-9]+)?$ ]] || die "--duration $duration: a number of seconds"
[[ "$delay" =~ ^[0-9]+$ ]] || die "--added-delay-us $delay: a whole number of microseconds"
case "$network" in veth|loopback) ;; *) die "--network $network: use veth or loopback";; esac
IFS=, read -ra controller_list <<< "$controllers"
for c in "${controller_list[@]}"; do
    [ -f "stacks/cart-$c.toml" ] || die "--controllers: $c: no stacks/cart-$c.toml (use pdp, lqr, lqr-difference)"
done

build_stack >/dev/null 2>&1 || build_stack
export PDP_BIN="$BIN"
mkdir -p "$out"
rm -f "$out"/*.json "$out"/*.log "$out"/*.timing
out=$(cd "$out" && pwd)

source scripts/lib/hosts.sh
make_hosts "$out" "$([ "$network" = loopback ] && echo loopback || echo 10.78.0)"

runs_done=0
common() { # common NAME RATE CONTROLLER: the --set flags of a run
    echo --set run.rate_hz="$2" --set run.duration_s="$duration" --set output.window_start_s="$(awk -v d="$duration" 'BEGIN { print d / 2 }')" \
        --set run.domain="bh$$-$((++runs_done))" --summary "$out/$1.json" --set output.timing_trace="$out/$1.timing"
}
one_host() { # one_host NAME RATE CONTROLLER
    # shellcheck disable=SC2046
    "$BIN/pdp-stack" run "$PWD/stacks/cart-$3.toml" $(common "$@") > "$out/$1.log" 2>&1 || { tail -5 "$out/$1.log" >&2; exit 1; }
}
two_hosts() { # two_hosts NAME RATE CONTROLLER
    local flags
    flags="$(common "$@") --set hosts.plant=$IPA --set hosts.controller=$IPB --set hosts.added_delay_us=$delay"
    # shellcheck disable=SC2086
    in_host "$PB" "$BIN/pdp-stack" run "$PWD/stacks/cart-$3.toml" $flags --host controller > "$out/$1.controller.log" 2>&1 &
    local controller=$! status=0
    # shellcheck disable=SC2086
    in_host "$PA" "$BIN/pdp-stack" run "$PWD/stacks/cart-$3.toml" $flags --host plant > "$out/$1.log" 2>&1 || status=$?
    wait "$controller" || status=$?
    [ "$status" = 0 ] || { tail -5 "$out/$1.log" "$out/$1.controller.log" >&2; exit 1; }
}

IFS=, read -ra rate_list <<< "$rates"
runs=$(( ${#rate_list[@]} * ${#controller_list[@]} * 2 ))
echo "bench-hosts: ${#rate_list[@]} rates x ${#controller_list[@]} controllers x (one host, two hosts) of $duration s: $runs runs, about $(awk -v n="$runs" -v d="$duration" 'BEGIN { printf "%.0f", n * (d + 2) / 60 + 0.5 }') min" >&2
for rate in "${rate_list[@]}"; do
    for c in "${controller_list[@]}"; do
        step "$rate Hz, $c: one host, then across two"
        one_host "one-$c-$rate" "$rate" "$c"
        two_hosts "two-$c-$rate" "$rate" "$c"
    done
done
for where in one two; do
    trace="$out/$where-${controller_list[0]}-1000.timing"
    [ -f "$trace" ] && "$BIN/pdp-timing" fit "$trace" --out "$out/timing-$where-host$([ $where = two ] && echo s).toml" 2>/dev/null
done
python3 scripts/lib/hosts-table.py "$out" "$rates" "$controllers" "$delay" "$network" > "$out/report.md"
cat "$out/report.md"
if [ -n "$publish" ]; then
    scripts/lib/publish-report.sh "$out" "$publish" "$invocation"
    # The timing models beside the report: `bench-noise.sh --timing-model`.
    for m in "$out"/timing-*.toml; do [ -f "$m" ] && cp "$m" "${publish%.md}/"; done
fi
