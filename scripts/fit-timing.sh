#!/usr/bin/env bash
# This machine's timing as a model file (wire::timing_model): a wall-clock
# run of the stack (the paper's PDP on the pendulum at 1 kHz, sensor noise
# of power 1e-10) that records its timing trace, then `pdp-timing fit`.
# `pdp-design noise|lqr --timing-model` and the noise study's synthetic
# timings use the model; the trace is kept beside it.
#
#   scripts/fit-timing.sh [--duration S] [--out FILE.toml]
#
# Defaults: 60 s, timing/this-machine.toml.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
die() { echo "fit-timing: $*" >&2; exit 2; }
duration=60 out=timing/this-machine.toml
while [ $# -gt 0 ]; do
    case "$1" in
        --duration) [ $# -ge 2 ] || die "--duration: needs a value"; duration=$2; shift 2;;
        --out) [ $# -ge 2 ] || die "--out: needs a value"; out=$2; shift 2;;
        -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
case "$duration" in ''|*[!0-9.]*) die "--duration $duration: a number of seconds";; esac
[ -d "$(dirname "$out")" ] || die "--out $out: its folder does not exist"
build_stack >/dev/null 2>&1 || build_stack
trace=${out%.toml}.timing
step "a $duration s wall run at 1 kHz, its timing trace to $trace"
"$BIN/pdp-stack" run stacks/latency.toml --set run.duration_s="$duration" --set noise.position_power=1e-10 \
    --set noise.velocity_power=0 --set output.timing_trace="$trace" --set run.domain="fit-timing-$$"
"$BIN/pdp-timing" fit "$trace" --out "$out"
"$BIN/pdp-timing" show "$trace"
