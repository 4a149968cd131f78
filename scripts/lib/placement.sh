# Placements of a process set on the CPUs: which CPUs each role runs on.
# Sourced, not run. Roles: clock (plant-proc, raw-chain source), relay
# (noise-proc, controller-proc, the raw chain's relays), recorder.
#
#   none   wherever the scheduler puts them
#   one    the loop (clock and relays) on the first CPU: a strictly
#          sequential chain, no hop crosses CPUs, no wake-up waits for an
#          idle CPU to come out of its sleep state; the recorder, off the
#          loop, on the last CPU
#   split  the clock and the recorder on the first CPU, the relays on the
#          second
#
# scripts/bench-latency.sh --placement measures them (docs/latency.md).
# The defaults, from those measurements: one for wall and for lockstep.
PLACEMENTS="none one split"
DEFAULT_WALL_PLACEMENT=one
DEFAULT_LOCKSTEP_PLACEMENT=one

# The wake paths (bus::wake), and why a comma-separated LIST of them
# is not one (nothing if it is).
WAKE_PATHS="futex fd-poll timed-wait"
wake_paths_error() {
    local w
    [ -n "$1" ] || { echo "--wake-paths: name at least one"; return 0; }
    for w in ${1//,/ }; do
        case " $WAKE_PATHS " in *" $w "*) ;; *) echo "--wake-paths $1: $w is not one of ${WAKE_PATHS// /, }"; return 0;; esac
    done
}

# placement_error NAME: why NAME is not a placement (nothing if it is one).
placement_error() {
    case " $PLACEMENTS " in *" $1 "*) return 0;; esac
    echo "--placement $1: use one of: $PLACEMENTS"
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

# placement_cpu NAME ROLE: the CPU list of ROLE under NAME (empty: none).
placement_cpu() {
    local first second
    read -r first second < <(python3 -c 'import os; c = sorted(os.sched_getaffinity(0)); print(c[0], c[-1])')
    case "$1:$2" in
        none:*) ;;
        one:recorder) echo "$second";;
        one:*) echo "$first";;
        split:relay) echo "$second";;
        split:*) echo "$first";;
    esac
}
