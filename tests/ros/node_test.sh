#!/usr/bin/env bash
# The node against a real rclpy client; run inside tests/ros/in_netns.sh.
#   tests/ros/node_test.sh BIN VENV N_FLUID DT
# Run 1: the full client (topics, services, parameters), stopped with SIGTERM.
# Run 2: ROS_DOMAIN_ID, namespace, node name and topic remapping, start paused,
# stopped with SIGINT.
# Each run must exit 0 on the signal.
set -euo pipefail
BIN=$1 VENV=$2 N=$3 DT=$4
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
source "$VENV/env.sh"
PY="$VENV/bin/python"
LOG=$(mktemp -d)
SCENE=config/scenes/ros_test_tank.yaml

stop_node() { # PID SIGNAL NAME
    kill -s "$2" "$1"
    local rc=0
    wait "$1" || rc=$?
    echo "--- node log ($3) ---"; cat "$LOG/$3.log"
    if [ "$rc" != 0 ]; then echo "node ($3) exited with $rc after SIG$2" >&2; exit 1; fi
    grep -q "shutting down (signal)" "$LOG/$3.log" || { echo "node ($3) did not shut down on SIG$2" >&2; exit 1; }
}

"$BIN" run "$SCENE" --ros-args -p publish_rate:=30.0 -p start_paused:=true >"$LOG/full.log" 2>&1 &
NODE=$!
rc=0
timeout 240 "$PY" tests/ros/node_client.py full "$N" "$DT" || rc=$?
stop_node $NODE TERM full
[ "$rc" = 0 ] || { echo "rclpy client failed ($rc)" >&2; exit 1; }

export ROS_DOMAIN_ID=7 # node and client on another domain: the node must honour it
"$BIN" run "$SCENE" --ros-args -r __ns:=/sim -r __node:=water -r fluid/particles:=water/cloud \
    -p start_paused:=true >"$LOG/names.log" 2>&1 &
NODE=$!
rc=0
timeout 120 "$PY" tests/ros/node_client.py names /sim water || rc=$?
stop_node $NODE INT names
[ "$rc" = 0 ] || { echo "rclpy client (names) failed ($rc)" >&2; exit 1; }
grep -q "on ROS domain 7" "$LOG/names.log" || { echo "the node did not take ROS_DOMAIN_ID=7" >&2; exit 1; }
echo "node_test.sh: all runs passed"
