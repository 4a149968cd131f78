#!/usr/bin/env bash
# The two transports for the hop between hosts, side by side on this
# machine: iceoryx2's zenoh tunnel (`iox2 link tunnel zenoh`, the crate
# iceoryx2-integrations-zenoh-link-tunnel-cli 0.10.0) and the stack's own
# bridge (pdp-bridge, zenoh 1.10, TCP only). For each: the cold build from
# crates.io into a target folder of its own (the install time), then the
# round trip of an 80-byte sample between two network namespaces joined by
# a veth pair: the tunnel with its default polling and with its reactive
# wake-up (tunnel-probe ping/pong), the bridge as the stack's whole loop
# across the hosts (lockstep, so the loop latency is the round trip plus the
# two relays). Report in DIR/report.md.
#
#   scripts/bench-tunnel.sh [--rounds N] [--reuse-builds] [--out DIR]
#       [--publish docs/NAME.md]
#
# Defaults: 1000 reactive rounds (100 polled: each takes 0.3 s), out/bench-tunnel.
# The cold builds take about 13 min on 2 cores; nothing else should run.
# Their times (cargo's own) go to DIR/builds.txt and the tunnel stays in
# DIR/tunnel: --reuse-builds takes both from an earlier run.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
source scripts/lib/hosts.sh
die() { echo "bench-tunnel: $*" >&2; exit 2; }

invocation="scripts/bench-tunnel.sh $*"
rounds=1000 out=out/bench-tunnel publish= reuse=
while [ $# -gt 0 ]; do
    case "$1" in
        --rounds|--out|--publish) [ $# -ge 2 ] || die "$1: needs a value";;&
        --rounds) rounds=$2; shift 2;;
        --out) out=$2; shift 2;;
        --publish) publish=$2; shift 2;;
        --reuse-builds) reuse=yes; shift;;
        -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || die "--rounds $rounds: a positive whole number"
build_stack >/dev/null 2>&1 || build_stack
mkdir -p "$out"
out=$(cd "$out" && pwd)
scratch=$(mktemp -d)
cleanup() { end_hosts; rm -rf "$scratch"; }
trap cleanup EXIT

built() { # built LOG CMD...: CMD's output into LOG; cargo's own build time, s, and the crates it compiled
    "${@:2}" > "$1" 2>&1 || { tail -5 "$1" >&2; exit 1; }
    awk '/Finished/ { t = 0; for (i = 1; i <= NF; i++) { if ($i ~ /^[0-9.]+m$/) t += 60 * $i; if ($i ~ /^[0-9.]+s$/) t += $i } }
        /^ *Compiling/ { n++ } END { printf "%.0f %d", t, n }' "$1"
}
tunnel=$out/tunnel/bin/iox2-link-tunnel-zenoh
if [ -z "$reuse" ] || [ ! -x "$tunnel" ] || [ ! -s "$out/builds.txt" ]; then
    step "cold build of the tunnel (cargo install iceoryx2-integrations-zenoh-link-tunnel-cli@0.10.0)"
    tunnel_build=$(CARGO_TARGET_DIR="$scratch/tunnel-target" built "$out/tunnel-build.log" \
        cargo install --root "$out/tunnel" iceoryx2-integrations-zenoh-link-tunnel-cli@0.10.0)
    rm -rf "$scratch/tunnel-target"
    step "cold build of pdp-bridge (cargo build --release -p bridge)"
    bridge_build=$(CARGO_TARGET_DIR="$scratch/bridge-target" built "$out/bridge-build.log" cargo build --release --locked -p bridge)
    rm -rf "$scratch/bridge-target"
    echo "$tunnel_build $bridge_build" > "$out/builds.txt"
fi
read -r tunnel_s tunnel_crates bridge_s bridge_crates < "$out/builds.txt"

config() { # config FILE PORT LISTEN [CONNECT]
    local connect=
    [ -z "${4:-}" ] || connect=", connect: { endpoints: [\"tcp/$4:$2\"] }"
    echo "{ mode: \"peer\", scouting: { multicast: { enabled: false } }, listen: { endpoints: [\"tcp/$3:$2\"] }$connect }" > "$1"
}
net=0
probe() { # probe NAME ROUNDS TUNNEL-FLAGS...: on a fresh pair of hosts (a killed run's ports linger)
    local name=$1 n=$2 pids=() status=0
    shift 2
    make_hosts "$out" 10.79.$((++net))
    config "$scratch/a.json5" 7448 "$IPA"; config "$scratch/b.json5" 7448 "$IPB" "$IPA"
    # nsenter itself (not a function's subshell) in the background, so that
    # the PIDs are the programs'.
    nsenter -t "$PA" -n -m "$tunnel" -z "$scratch/a.json5" -a 'probe/*' "$@" > "$out/$name.tunnel-a.log" 2>&1 & pids+=($!)
    nsenter -t "$PB" -n -m "$tunnel" -z "$scratch/b.json5" -a 'probe/*' "$@" > "$out/$name.tunnel-b.log" 2>&1 & pids+=($!)
    nsenter -t "$PB" -n -m "$BIN/tunnel-probe" pong --seconds 900 > "$out/$name.pong.log" 2>&1 & pids+=($!)
    in_host "$PA" "$BIN/tunnel-probe" ping --rounds "$n" > "$out/$name.txt" 2>&1 || status=$?
    kill -KILL "${pids[@]}" 2>/dev/null || true
    wait "${pids[@]}" 2>/dev/null || true
    [ "$status" = 0 ] || { cat "$out/$name.txt" >&2; exit 1; }
}
step "the tunnel, default polling: $(( rounds / 10 )) round trips"
probe tunnel-poll $(( rounds / 10 ))
step "the tunnel, reactive (--reactive, woken by the probe's events): $rounds round trips"
probe tunnel-reactive "$rounds" --reactive --listener probe/ping --listener probe/pong
step "pdp-bridge: the stack across the hosts, lockstep, $rounds ticks"
make_hosts "$out" 10.79.$((++net))
flags=(--set run.mode=lockstep --set run.rate_hz=1000 --set run.duration_s="$(awk -v n="$rounds" 'BEGIN { print n / 1000 }')"
    --set output.window_start_s=0 --set hosts.plant="$IPA" --set hosts.controller="$IPB" --set run.domain="bt$$")
in_host "$PB" "$BIN/pdp-stack" run "$PWD/stacks/cart-pdp.toml" "${flags[@]}" --host controller > "$out/bridge.controller.log" 2>&1 &
controller=$!
PDP_BIN="$BIN" in_host "$PA" "$BIN/pdp-stack" run "$PWD/stacks/cart-pdp.toml" "${flags[@]}" --host plant \
    --summary "$out/bridge.json" > "$out/bridge.log" 2>&1 || { tail -5 "$out/bridge.log" >&2; exit 1; }
wait "$controller" || { tail -5 "$out/bridge.controller.log" >&2; exit 1; }

python3 - "$out" "$tunnel_s" "$tunnel_crates" "$bridge_s" "$bridge_crates" > "$out/report.md" <<'PY'
import json, re, sys
out, tunnel_s, tunnel_crates, bridge_s, bridge_crates = sys.argv[1:]
def probe(name):
    text = open(f"{out}/{name}.txt").read()
    m = re.search(r"(\d+) of (\d+) round trips, (\d+) lost: p50 ([\d.]+) us, p99 ([\d.]+) us, max ([\d.]+) us; (\d+) 1-ms", text)
    return m.groups()
lat = json.load(open(f"{out}/bridge.json"))["timing"]["loop_latency"]
print("# The hop between hosts: the iceoryx2 tunnel and pdp-bridge\n")
print("Two network namespaces joined by a veth pair; an 80-byte sample each way. The tunnel's figures are one")
print("round trip of `tunnel-probe` (publish and notify, through both tunnels and back); pdp-bridge's are the")
print("stack's whole loop across the hosts in lockstep (plant to noise-proc, through both bridges to")
print("controller-proc and back: a round trip plus the two relays).\n")
print("| transport | cold build (crates compiled) | round trips (lost) | p50 / p99 / max (us) | note |")
print("|---|---|---|---|---|")
for name, note in [("tunnel-poll", "default: polls every 100 ms"), ("tunnel-reactive", "`--reactive --listener probe/ping --listener probe/pong`")]:
    got, n, lost, p50, p99, mx, empty = probe(name)
    print(f"| iceoryx2 tunnel 0.10.0 | {tunnel_s} s ({tunnel_crates}) | {got} of {n} ({lost}) | {p50} / {p99} / {mx} | {note}; {empty} 1-ms waits ended without the sample |")
print(f"| pdp-bridge (zenoh 1.10, TCP) | {bridge_s} s ({bridge_crates}) | {lat['count']} ticks | {lat['p50_us']:.1f} / {lat['p99_us']:.1f} / {lat['max_us']:.1f} | the stack's loop across the hosts, lockstep |")
PY
cat "$out/report.md"
[ -z "$publish" ] || scripts/lib/publish-report.sh "$out" "$publish" "$invocation"
