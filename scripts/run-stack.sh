#!/usr/bin/env bash
# Runs one process set: controller-proc, noise-proc and plant-proc (and the
# recorder, with --record) in one bus domain, and stops every one of them (by
# PID) when the run ends, when one of them fails, or on Ctrl-C. With
# --restart, a listed process that dies while the plant runs is started again
# with the same arguments (at most --max-restarts times each; never after
# exit status 2, bad input). After a death the launcher first gives the
# plant's watchdog time to reach its safe state (W + 20 ticks, at least
# 0.1 s), then restarts the process or stops the set. Afterwards the
# domain's iceoryx2 files are removed and checked gone. Exit status: 0 if
# every process succeeded (or was restarted); otherwise the first failing
# process's status (2 for bad input). A recorder that dies mid-run only costs
# the recording.
#
#   scripts/run-stack.sh --plant FILE --controller FILE --mode wall|lockstep \
#       --rate HZ --duration S --initial q1,q2,... [--noise-power P] \
#       [--velocity-noise-power P] [--noise-sample-time S] [--seed N] \
#       [--domain D] [--summary FILE] [--window-start S] [--trace FILE] [--velocity sensor|difference] \
#       [--saturation U] [--label TEXT] [--rt] [--placement none|one|split] [--cpu CPUS] \
#       [--wake-path futex|fd-poll|timed-wait] \
#       [--watchdog TICKS] [--safe-state zero|hold] [--after-trip resume|stay] \
#       [--restart controller,noise] [--max-restarts N] [--input-limit U] \
#       [--fault-nan-from TICK] [--timing-trace FILE] [--replay FILE] \
#       [--record save:FILE.rrd|stream:FILE.rrd|connect[:URL]|spawn|none]
#
# --mode replay --replay FILE: lockstep under a timing trace (recorded with
# --timing-trace, or made by pdp-timing synth). --placement puts the
# processes on CPUs (scripts/lib/placement.sh; default one, the measured
# best); --cpu CPUS puts every process on those instead.
#
# Binaries: $PDP_BIN if set (the tests use their own build), else the release
# build, brought up to date first.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

usage() { sed -n '2,32p' "$0" | sed 's/^# \{0,1\}//' >&2; }
die() { echo "run-stack: $*" >&2; exit 2; }

plant= controller= mode= rate= duration= initial=
noise=0 vnoise=0 sample_time= seed=1 domain="run-$$" summary= window= trace=
velocity=sensor saturation= label= rt= cpu= placement= wake= record=none restart= max_restarts=3
plant_flags=() # plant-proc's watchdog and validation flags, passed through
fault=() # controller-proc's fault injection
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
        --window-start) window=$2; shift 2;;
        --trace) trace=$2; shift 2;;
        --velocity) velocity=$2; shift 2;;
        --saturation) saturation=$2; shift 2;;
        --label) label=$2; shift 2;;
        --rt) rt=--rt; shift;;
        --cpu) cpu=$2; shift 2;;
        --placement) placement=$2; shift 2;;
        --wake-path) wake=$2; shift 2;;
        --watchdog|--safe-state|--after-trip|--input-limit|--timing-trace|--replay) plant_flags+=("$1=$2"); shift 2;;
        --fault-nan-from) fault=("$1=$2"); shift 2;;
        --record) record=$2; shift 2;;
        --restart) restart=$2; shift 2;;
        --max-restarts) max_restarts=$2; shift 2;;
        -h|--help) usage; exit 0;;
        *) die "unknown option $1 (see --help)";;
    esac
done
for v in plant controller mode rate duration initial; do
    [ -n "${!v}" ] || die "--$v is required (see --help)"
done
source "$root/scripts/lib/placement.sh"
if [ -z "$placement" ]; then
    case "$mode" in wall) placement=$DEFAULT_WALL_PLACEMENT;; *) placement=$DEFAULT_LOCKSTEP_PLACEMENT;; esac
fi
why=$(placement_error "$placement"); [ -z "$why" ] || die "$why"
if [ -n "$cpu" ]; then why=$(cpu_error "$cpu") || true; [ -z "$why" ] || die "$why"; fi
case "$wake" in
    ""|futex|fd-poll|timed-wait) ;;
    *) die "--wake-path $wake: use futex, fd-poll or timed-wait";;
esac
for n in ${restart//,/ }; do
    case "$n" in controller|noise) ;; *) die "--restart $restart: a list of controller and noise (controller,noise)";; esac
done
case "$max_restarts" in
    ''|*[!0-9]*) die "--max-restarts $max_restarts: a whole number";;
esac
case "$domain" in
    *[!A-Za-z0-9-]*|-*|"") die "--domain \"$domain\": use letters, digits and '-' (no '/', '.', '_')";;
esac
[ ${#domain} -le 32 ] || die "--domain \"$domain\": must be 1 to 32 characters"
rec_args=()
case "$record" in
    none) ;;
    save:?*) rec_args=(--save "${record#save:}");;
    stream:?*) rec_args=(--save "${record#stream:}" --no-footer);; # flat memory on long runs
    connect) rec_args=(--connect);;
    connect:?*) rec_args=(--connect "${record#connect:}");;
    spawn) rec_args=(--spawn);;
    *) die "--record $record: use save:FILE.rrd, stream:FILE.rrd, connect, connect:URL, spawn or none";;
esac
wd_ticks=20
for f in "${plant_flags[@]}"; do case "$f" in --watchdog=*) wd_ticks=${f#--watchdog=};; esac; done
grace=$(awk -v w="$wd_ticks" -v r="$rate" 'BEGIN { g = 0.1; if (r + 0 > 0) g = (w + 20) / r; if (g < 0.1) g = 0.1; printf "%.3f", g }')
[ -z "$sample_time" ] && sample_time=$(awk -v r="$rate" 'BEGIN { if (r > 0) printf "%.9g", 1 / r; else print 0.001 }')

if [ -z "${PDP_BIN:-}" ]; then
    source "$root/scripts/lib/env.sh"
    (cd "$root" && build_stack) # a no-op when nothing changed
    PDP_BIN=$BIN
fi

declare -A pid_of=() cmd_of=() restarts=()
names=()
stopping=0

stop_all() {
    stopping=1
    for n in "${names[@]}"; do
        kill -TERM "${pid_of[$n]}" 2>/dev/null || true
    done
}
on_signal() { echo "run-stack: interrupted: stopping the set" >&2; interrupted=1; stop_all; }
interrupted=0
trap on_signal INT TERM

# Each process pins itself (--cpu, checked against the CPUs that exist).
cpu_of() { local c=${cpu:-$(placement_cpu "$placement" "$1")}; [ -z "$c" ] || echo "--cpu $c"; }
start() { # name, command...
    local name=$1; shift
    local role=relay
    case "$name" in plant) role=clock;; recorder) role=recorder;; esac
    cmd_of[$name]="$(printf '%q ' "$@") $(cpu_of "$role")"
    names+=("$name")
    spawn "$name"
}
spawn() { eval "${cmd_of[$1]} &"; pid_of[$1]=$!; }
# Whether process $1, just ended with status $2, is to be started again.
restart_due() {
    [ "$2" -ne 0 ] && [ "$2" -ne 2 ] && [ "$stopping" = 0 ] && [ "$interrupted" = 0 ] || return 1
    [[ ",$restart," == *",$1,"* ]] && [ "${restarts[$1]:-0}" -lt "$max_restarts" ] || return 1
    local state=
    [ -z "${done_[plant]:-}" ] && read -r _ _ state _ 2>/dev/null <"/proc/${pid_of[plant]}/stat"
    [ -n "$state" ] && [ "$state" != Z ] # the plant runs (a zombie has ended)
}

common=(--domain "$domain" ${wake:+--wake-path "$wake"})
wait_rec=
if [ ${#rec_args[@]} -gt 0 ]; then
    start recorder "$PDP_BIN/recorder" "${rec_args[@]}" --plant "$plant" --controller "$controller" --rate "$rate" \
        --recording-id "$domain" --run-info "mode $mode, $rate Hz, $duration s from q = ($initial)" \
        --run-info "sensor noise: position power $noise, velocity power $vnoise, sample time $sample_time s, seed $seed" \
        "${common[@]}"
    wait_rec=--wait-for-recorder
fi
start controller "$PDP_BIN/controller-proc" --controller "$controller" --plant "$plant" --rate "$rate" \
    --velocity "$velocity" ${saturation:+--saturation "$saturation"} "${fault[@]}" "${common[@]}"
start noise "$PDP_BIN/noise-proc" --position-noise-power "$noise" --velocity-noise-power "$vnoise" \
    --sample-time "$sample_time" --seed "$seed" "${common[@]}"
start plant "$PDP_BIN/plant-proc" --plant "$plant" --rate "$rate" --duration "$duration" --mode "$mode" \
    --initial="$initial" ${summary:+--summary "$summary"} ${window:+--window-start "$window"} ${trace:+--trace "$trace"} \
    ${label:+--label "$label"} $rt $wait_rec "${plant_flags[@]}" "${common[@]}"
pids=; for n in "${names[@]}"; do pids+="${pids:+, }$n ${pid_of[$n]}"; done
echo "run-stack: domain $domain: $pids" >&2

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
        if restart_due "$n" "$rc"; then
            restarts[$n]=$(( ${restarts[$n]:-0} + 1 ))
            sleep "$grace" || true # the plant reaches its safe state first
            spawn "$n"
            echo "run-stack: $n ended with status $rc: restarted it with the same arguments as pid ${pid_of[$n]} (${restarts[$n]} of $max_restarts)" >&2
            continue
        fi
        done_[$n]=$rc
        if [ "$n" = recorder ] && [ "$rc" -ne 0 ] && [ "$rc" -ne 2 ]; then
            echo "run-stack: the recorder ended with status $rc: the run goes on unrecorded" >&2
        elif [ "$rc" -ne 0 ] && [ "$status" -eq 0 ]; then
            status=$rc
            [ "$interrupted" = 1 ] || echo "run-stack: $n failed (status $rc): stopping the set" >&2
            # a dead peer: the plant's watchdog reaches its safe state first
            [ "$n" = plant ] || [ "$stopping" = 1 ] || [ "$interrupted" = 1 ] || sleep "$grace" || true
            stop_all
        fi
    done
    # (a Ctrl-C in a terminal signals the sleep too: that must not end the script)
    [ ${#done_[@]} -eq ${#names[@]} ] || sleep 0.1 || true
done
trap - INT TERM

if ! "$PDP_BIN/pdp-domain" clean --domain "$domain"; then
    [ "$status" -ne 0 ] || status=1
fi
if [ "$interrupted" = 1 ] && [ "$status" -eq 0 ]; then status=130; fi
exit "$status"
