#!/usr/bin/env bash
# Issue 21: every probe on a topic, and the bodies' fluid wrench, as the report has
# them. Runs inside tests/ros/in_netns.sh.   tests/ros/probe_test.sh FLUIDRIG VENV
set -euo pipefail
BIN=$1 VENV=$2
cd "$(dirname "$0")/../.."
# shellcheck disable=SC1091
source "$VENV/env.sh"
PY="$VENV/bin/python"
LOG=$(mktemp -d)
SCENE=tests/data/ros_probe_tank.yaml
trap 'kill -9 $(jobs -p) 2>/dev/null || true' EXIT
"$BIN" simulate "$SCENE" --report "$LOG/report.json" > "$LOG/simulate.log" 2>&1
"$BIN" run "$SCENE" --ros-args -p start_paused:=true > "$LOG/node.log" 2>&1 &
NODE=$!
"$PY" tests/ros/probe_client.py listen 4 "$LOG/got.json"
kill -INT "$NODE"
wait "$NODE"
echo "--- node log ---"; cat "$LOG/node.log"
"$PY" tests/ros/probe_client.py check "$LOG/got.json" "$LOG/report.json"
