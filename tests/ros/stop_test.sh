#!/usr/bin/env bash
# A node stopped for a moment (SIGSTOP, then SIGCONT: what Ctrl-Z and fg, or a debugger
# attaching, do) must not go on deaf: RustDDS's threads end on the EINTR that follows,
# and the node must then exit with status 1 and say why (its watchdog), or, where they
# survived, still have them. Ctrl-Z itself (SIGTSTP) is ignored. Runs inside
# tests/ros/in_netns.sh.
#   tests/ros/stop_test.sh FLUIDRIG SCENE
set -euo pipefail
BIN=$1 SCENE=$2
cd "$(dirname "$0")/../.."
# shellcheck source=lib.sh
source tests/ros/lib.sh
export FLUIDRIG_LOOPBACK_ONLY=1
LOG=$(mktemp -d)
"$BIN" run "$SCENE" > "$LOG/node.log" 2>&1 &
N=$!
trap 'kill -9 "$N" 2>/dev/null || true' EXIT
wait_for "$LOG/node.log" "on ROS domain" 10
dds_threads() { cat /proc/"$N"/task/*/comm 2>/dev/null | grep -c '^RustDDS' || true; }
[ "$(dds_threads)" = 2 ] || { echo "stop_test.sh: expected RustDDS's two threads, found $(dds_threads)"; exit 1; }
kill -TSTP "$N"
sleep 1
grep -q "^State:.*[RS]" /proc/"$N"/status || { echo "stop_test.sh: SIGTSTP stopped the node"; exit 1; }
echo "ok: SIGTSTP (Ctrl-Z) ignored"
kill -STOP "$N"; sleep 1; kill -CONT "$N"
rc=alive
for _ in $(seq 50); do
    if ! kill -0 "$N" 2>/dev/null; then rc=exited; break; fi
    sleep 0.1
done
if [ "$rc" = exited ]; then
    nrc=0; wait "$N" || nrc=$?
    tail -5 "$LOG/node.log"
    [ "$nrc" = 1 ] || { echo "stop_test.sh: the node exited $nrc, expected 1"; exit 1; }
    grep -q "can no longer be reached" "$LOG/node.log" || { echo "stop_test.sh: no message saying why"; exit 1; }
    echo "ok: after SIGSTOP and SIGCONT the node's DDS stopped and the node exited 1, saying why"
else
    [ "$(dds_threads)" = 2 ] || { echo "stop_test.sh: alive after SIGSTOP/SIGCONT with $(dds_threads) RustDDS threads: deaf"; exit 1; }
    echo "ok: after SIGSTOP and SIGCONT the node's DDS threads still run"
    kill -INT "$N"; wait "$N" || true
fi
echo "stop_test.sh: all checks passed"
