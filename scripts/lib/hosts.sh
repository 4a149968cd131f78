# Two hosts on this machine for the scripts that measure across hosts:
# each a shell holding a network and a mount namespace with private
# /dev/shm and /tmp/iceoryx2 and loopback up, joined by a veth pair of a
# /30 network. Sourced, not run: `make_hosts DIR NET` (again for a fresh
# pair, on another NET) sets PA and PB (the
# holders' PIDs), IPA and IPB; `in_host PID CMD...` runs a command inside;
# the holders are killed on exit, and the namespaces, the mounts and the
# veth pair go with them. (The holder inside is what is killed: `unshare
# --fork` itself ignores SIGTERM and SIGINT while its child runs.)

holders=()
end_hosts() { [ ${#holders[@]} -eq 0 ] || kill -KILL "${holders[@]}" 2>/dev/null || true; }
trap end_hosts EXIT

start_host() { # start_host FILE [--net]: starts a host, its holder's PID into FILE
    unshare ${2:-} --mount --fork sh -c "mount --make-rprivate / && mount -t tmpfs -o size=256m tmpfs /dev/shm && \
        mkdir -p /tmp/iceoryx2 && mount -t tmpfs tmpfs /tmp/iceoryx2 && ip link set lo up && echo \$\$ > $1 && exec sleep infinity" &
    holders+=($!)
}

make_hosts() { # make_hosts DIR NET (NET: the first three octets, 10.78.0; or loopback: the machine's own network, 127.0.0.1 and .2)
    command -v unshare >/dev/null && command -v ip >/dev/null || { echo "needs unshare and ip (util-linux, iproute2)" >&2; exit 2; }
    local net=--net
    [ "$2" != loopback ] || net=
    rm -f "$1/plant.pid" "$1/controller.pid"
    start_host "$1/plant.pid" $net; start_host "$1/controller.pid" $net
    for _ in $(seq 100); do [ -s "$1/plant.pid" ] && [ -s "$1/controller.pid" ] && break; sleep 0.05; done
    PA=$(cat "$1/plant.pid") PB=$(cat "$1/controller.pid") IPA=$2.1 IPB=$2.2
    holders+=("$PA" "$PB")
    if [ "$2" = loopback ]; then
        IPA=127.0.0.1 IPB=127.0.0.2
        return
    fi
    hosts_made=$(( ${hosts_made:-0} + 1 ))
    local va="h$$x${hosts_made}a" vb="h$$x${hosts_made}b"
    ip link add "$va" type veth peer name "$vb"
    ip link set "$va" netns "$PA"; ip link set "$vb" netns "$PB"
    nsenter -t "$PA" -n ip addr add "$IPA/30" dev "$va"; nsenter -t "$PA" -n ip link set "$va" up
    nsenter -t "$PB" -n ip addr add "$IPB/30" dev "$vb"; nsenter -t "$PB" -n ip link set "$vb" up
}

in_host() { local pid=$1; shift; nsenter -t "$pid" -n -m "$@"; }  # (-n: the machine's own network for loopback hosts)
