# Placements of a process set on the CPUs, for the scripts that start the
# raw chains themselves: the presets of stack files (none, one, split; what
# each does: stack/src/placement.rs), asked of `pdp-stack placement`.
# Sourced, not run. Roles: clock (plant-proc, raw-chain source), relay
# (noise-proc, controller-proc, the raw chain's relays), recorder.
#
# scripts/bench-latency.sh --placement measures them (docs/latency.md).
# The defaults, from those measurements: one for wall and for lockstep.
DEFAULT_WALL_PLACEMENT=one
DEFAULT_LOCKSTEP_PLACEMENT=one

# wake_paths_error LIST: why a comma-separated LIST of wake paths
# (bus::wake) is not one (nothing if it is); pdp-stack knows the names.
wake_paths_error() {
    local w why
    [ -n "$1" ] || { echo "--wake-paths: name at least one"; return 0; }
    for w in ${1//,/ }; do
        why=$("$PDP_BIN/pdp-stack" check stacks/latency.toml --set "placement.wake_path=$w" 2>&1 >/dev/null) ||
            { echo "--wake-paths $1: ${why#*placement.wake_path: }"; return 0; }
    done
}

# placement_error NAME [SLICES]: why NAME is not a placement, or SLICES
# not a name of placement.slices (nothing if both are); pdp-stack knows
# the presets ($PDP_BIN: the build's programs).
placement_error() {
    local why
    why=$("$PDP_BIN/pdp-stack" placement "$1" --slices "${2:-chain}" 2>&1 >/dev/null) && return 0
    case "$why" in
        *placement.slices:*) echo "--slices ${why#pdp-stack: placement.slices: }";;
        *) echo "--placement ${why#pdp-stack: placement.preset: }";;
    esac
}

# cpu_error LIST: why LIST (0, 1, 0,1, 0-1) does not name CPUs of this
# machine (nothing if it does); each process checks its --cpu again.
cpu_error() {
    python3 - "$1" <<'PY'
import os, sys
allowed = sorted(os.sched_getaffinity(0))
have = f"{allowed[0]}-{allowed[-1]}" if allowed == list(range(allowed[0], allowed[-1] + 1)) else str(allowed)
for part in sys.argv[1].split(","):
    lo, _, hi = part.partition("-")
    if not (lo.isdigit() and (hi.isdigit() or not _)) or (hi and int(hi) < int(lo)):
        sys.exit(print(f"--cpu {sys.argv[1]}: {part!r} is not a CPU number or range"))
    for cpu in range(int(lo), int(hi or lo) + 1):
        if cpu not in allowed:
            sys.exit(print(f"--cpu {sys.argv[1]}: CPU {cpu} does not exist here (this process may use CPUs {have})"))
PY
}

# placement_slice NAME ROLE SLICES: the time slice in us that ROLE (plant,
# noise, controller, recorder) asks for under placement NAME and
# placement.slices SLICES (empty: the kernel's).
placement_slice() {
    "$PDP_BIN/pdp-stack" placement "$1" --slices "$3" | awk -v r="$2" '$1 == r && $3 != "-" { print $3 }'
}

# placement_cpu NAME ROLE: the CPU list of ROLE (clock, relay, recorder)
# under NAME (empty: unpinned), as pdp-stack places a stack's processes.
placement_cpu() {
    local role=$2
    case "$role" in clock) role=plant;; relay) role=noise;; esac
    "$PDP_BIN/pdp-stack" placement "$1" | awk -v r="$role" '$1 == r && $2 != "-" { print $2 }'
}
