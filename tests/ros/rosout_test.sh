#!/usr/bin/env bash
# Issue 21: the node logs to /rosout, honouring --log-level. Runs inside
# tests/ros/in_netns.sh.   tests/ros/rosout_test.sh FLUIDRIG VENV
set -euo pipefail
BIN=$1 VENV=$2
cd "$(dirname "$0")/../.."
# shellcheck disable=SC1091
source "$VENV/env.sh"
PY="$VENV/bin/python"
LOG=$(mktemp -d)
SCENE=config/scenes/ros_test_tank.yaml
trap 'kill -9 $(jobs -p) 2>/dev/null || true' EXIT
run() { # NAME ARGS...: the node, and a listener that joins after it started
    local name=$1; shift
    "$BIN" run "$SCENE" --ros-args -p start_paused:=true "$@" > "$LOG/$name.log" 2>&1 &
    local node=$!
    sleep 1
    "$PY" tests/ros/rosout_client.py listen 4 "$LOG/$name.json"
    kill -INT "$node"
    wait "$node"
    echo "--- node log ($name) ---"; cat "$LOG/$name.log"
}
run info
run warn --log-level warn -p no_such_parameter:=1
grep -q "on ROS domain" "$LOG/warn.log" && { echo "rosout_test.sh: --log-level warn still prints INFO to stderr"; exit 1; }
grep -q "warning: ignoring unknown parameter" "$LOG/warn.log" || { echo "rosout_test.sh: the warning is missing from stderr"; exit 1; }
"$PY" tests/ros/rosout_client.py check "$LOG/info.json" "$LOG/warn.json"
