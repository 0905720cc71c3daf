#!/usr/bin/env bash
# Runs CMD in a private network namespace holding only loopback, with multicast routed
# over it, so that no DDS packet can leave the machine. Needs root (CI runs as root).
#   tests/ros/in_netns.sh CMD [ARGS...]
set -euo pipefail
if [ "${FLUIDRIG_IN_NETNS:-}" != "1" ]; then
    if [ "$(id -u)" != "0" ]; then
        echo "in_netns.sh: needs root for 'unshare --net' (or run inside ../shared/tools/isolated)" >&2
        exit 2
    fi
    exec unshare --net env FLUIDRIG_IN_NETNS=1 bash "$0" "$@"
fi
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
# Only loopback may exist here: refuse to go on otherwise.
if ip -o link show | grep -v ' lo:' | grep -q .; then
    echo "in_netns.sh: interfaces other than lo in this namespace; refusing to start DDS" >&2
    exit 2
fi
exec "$@"
