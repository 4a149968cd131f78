#!/usr/bin/env bash
# One process set from flags, for scripting: each --FLAG VALUE sets the
# stack-file field it names (stacks/README.md) and `pdp-stack run` does the
# rest (checks, start, supervision, ordered stop, clean-up; exit 2 for bad
# input). The flags are the keys of `field` below; --plant, --controller,
# --mode, --rate, --duration and --initial are required; --rt takes no value.
# Binaries: $PDP_BIN, else the release build (brought up to date first).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
declare -A field=([plant]=plant.file [controller]=controller.file [mode]=run.mode [rate]=run.rate_hz
    [duration]=run.duration_s [initial]=plant.initial [noise-power]=noise.position_power [seed]=noise.seed
    [velocity-noise-power]=noise.velocity_power [noise-sample-time]=noise.sample_time_s [domain]=run.domain
    [summary]=output.summary [window-start]=output.window_start_s [trace]=output.trace [label]=run.label
    [timing-trace]=output.timing_trace [replay]=run.replay [velocity]=controller.velocity [record]=output.record
    [saturation]=controller.saturation [placement]=placement.preset [cpu]=placement.cpus [rt]=placement.rt
    [wake-path]=placement.wake_path [watchdog]=plant.watchdog_ticks [safe-state]=plant.safe_state
    [after-trip]=plant.after_trip [input-limit]=plant.input_limit [restart]=supervision.restart
    [max-restarts]=supervision.max_restarts [fault-nan-from]=controller.fault_nan_from)
sets=()
while [ $# -gt 0 ]; do
    name=${1#--}; [ "$1" = --rt ] && set -- --rt true "${@:2}"
    [ -n "${field[$name]:-}" ] || { echo "run-stack: unknown option $1 (see the top of $0)" >&2; exit 2; }
    [ $# -ge 2 ] || { echo "run-stack: $1: needs a value" >&2; exit 2; }
    case "$name" in initial) v="[$2]";; restart) v="[\"${2//,/\",\"}\"]";; *) v=$2;; esac
    sets+=(--set "${field[$name]}=$v"); shift 2
done
[ -n "${PDP_BIN:-}" ] || { source "$root/scripts/lib/env.sh"; (cd "$root" && build_stack); PDP_BIN=$BIN; }
exec "$PDP_BIN/pdp-stack" run - "${sets[@]}" --bin "$PDP_BIN" <<< $'[run]\n[plant]\n[controller]' # exec: signals reach it
