#!/usr/bin/env bash
# Issue 22: the node under a storm of service calls from 8 rclpy clients (and a
# subscriber joining and leaving), tests/ros/faults_client.py storm; then SIGINT must
# still end it cleanly, having sent every message. Runs inside tests/ros/in_netns.sh.
#   tests/ros/storm_test.sh FLUIDRIG VENV SCENE CLIENTS CALLS [MINUTES [SPAWN_AT [CUBE]]]
# (SPAWN_AT X,Y,Z: where spawns go, above the scene's water; CUBE their size; the
# defaults suit ros_test_tank). STORM_FLAGS in the environment go to the storm client:
# --clean (the clients shut rclpy down instead of ending as killed processes do),
# --no-churn (no subscriber joining and leaving).
set -euo pipefail
BIN=$1 VENV=$2 SCENE=$3 CLIENTS=$4 CALLS=$5 MINUTES=${6:-} SPAWN_AT=${7:-} CUBE=${8:-}
cd "$(dirname "$0")/../.."
# shellcheck disable=SC1091
source "$VENV/env.sh"
PY="$VENV/bin/python"
export FLUIDRIG_LOOPBACK_ONLY=1
LOG=$(mktemp -d)
"$BIN" run "$SCENE" > "$LOG/node.log" 2>&1 &
N=$!
# The client in a process group of its own (job control: same session, so the same
# scheduler autogroup; setsid's new session starved the clients), with its storm
# clients and churn subscriber: whatever fails below, neither the node nor any of them
# outlives the test (a churn subscriber once ran on for half an hour after its parent
# aborted).
set -m
"$PY" tests/ros/faults_client.py storm "$CLIENTS" "$CALLS" --pid "$N" ${MINUTES:+--minutes "$MINUTES"} \
    ${SPAWN_AT:+--spawn-at "$SPAWN_AT"} ${CUBE:+--cube "$CUBE"} ${STORM_FLAGS:-} &
C=$!
set +m
trap 'kill -9 "$N" 2>/dev/null || true; kill -9 -- -"$C" 2>/dev/null || true' EXIT
rc=0
wait "$C" || rc=$?
kill -INT "$N"
nrc=0; wait "$N" || nrc=$?
echo "--- node log (last lines) ---"; tail -20 "$LOG/node.log"
[ "$rc" = 0 ] || { echo "storm_test.sh: the storm client failed ($rc)"; exit 1; }
[ "$nrc" = 0 ] || { echo "storm_test.sh: the node exited $nrc after SIGINT"; exit 1; }
grep -q "shutting down (signal)" "$LOG/node.log" || { echo "storm_test.sh: no clean shutdown"; exit 1; }
# No subscriber here stops acknowledging, so the node sends every message: a cloud
# window sized for 100,000 points (111) on this tank lost 122 clouds in one round, to
# the joining subscriber and the watcher alike.
if grep -q "messages not sent" "$LOG/node.log"; then
    echo "storm_test.sh: the node did not send everything: $(grep "messages not sent" "$LOG/node.log")"
    exit 1
fi
echo "storm_test.sh: all checks passed"
