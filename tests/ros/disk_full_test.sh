#!/usr/bin/env bash
# Issue 22: the disk fills while the node records. On a 600 KiB tmpfs (its own mount
# namespace) the node records the test tank; an rclpy client watches /clock and the
# cloud and asks get_simulation_state all along. The node must log the error once, say
# it in get_simulation_state, go on publishing and answering, and exit 0 on SIGINT; the
# bag, copied off the full disk and reindexed, must read whole with rosbags up to its
# last closed chunk. Runs inside tests/ros/in_netns.sh.
#   tests/ros/disk_full_test.sh FLUIDRIG VENV WORKDIR POINTS
set -euo pipefail
if [ "${FLUIDRIG_IN_MOUNTNS:-}" != "1" ]; then
    exec unshare --mount --propagation private env FLUIDRIG_IN_MOUNTNS=1 bash "$0" "$@"
fi
BIN=$1 VENV=$2 W=$3 POINTS=$4
cd "$(dirname "$0")/../.."
# shellcheck disable=SC1091
source "$VENV/env.sh"
PY="$VENV/bin/python"
export FLUIDRIG_LOOPBACK_ONLY=1
mkdir -p "$W/small"
mount -t tmpfs -o size=600k tmpfs "$W/small"

# shellcheck source=lib.sh
source tests/ros/lib.sh

"$BIN" run config/scenes/ros_test_tank.yaml --record "$W/small/bag" > "$W/node.log" 2>&1 &
N=$!
# Whatever fails below, the node does not outlive the test.
trap 'kill -9 "$N" 2>/dev/null || true' EXIT
wait_for "$W/node.log" "recording to" 60
"$PY" tests/ros/faults_client.py watch 24 "$W/watch.json" > "$W/watch.log" 2>&1 &
C=$!
wait_for "$W/node.log" "recording stopped" 60
df -k "$W/small" | tail -1
rc=0; wait "$C" || rc=$?
cat "$W/watch.log"
[ "$rc" = 0 ] || { echo "disk_full_test.sh: the watching client failed ($rc)"; exit 1; }
kill -INT "$N"
rc=0; wait "$N" || rc=$?
cat "$W/node.log"
[ "$rc" = 0 ] || { echo "disk_full_test.sh: the node exited $rc after SIGINT"; exit 1; }
n=$(grep -c "No space left on device" "$W/node.log" || true)
[ "$n" = 1 ] || { echo "disk_full_test.sh: the full disk was logged $n times, not once"; exit 1; }
"$PY" - "$W/watch.json" <<'PYEOF'
import json, sys
w = json.load(open(sys.argv[1]))
said = [t for t, _, code, msg in w["state"] if "No space left on device" in msg]
assert said, "get_simulation_state never said the recording stopped"
t_full = said[0]
assert all(code == 1 for _, _, code, _ in w["state"]), "get_simulation_state answered with a failure"
assert all(s == 1 for _, s, _, _ in w["state"]), "the simulation stopped playing"
assert w["unanswered"] == 0, f"{w['unanswered']} get_simulation_state calls unanswered"
late = lambda k: [t for t in w[k] if t > t_full + 2.0]
end = max(w["clock"] + w["cloud"])
print(f"ok: after the disk filled: {len(late('clock'))} /clock messages and {len(late('cloud'))} clouds, "
      f"{sum(1 for t, *_ in w['state'] if t > t_full)} state answers, the last message {end - t_full:.1f} s after")
assert len(late("clock")) >= 20 and len(late("cloud")) >= 20, "the node stopped publishing when the disk filled"
PYEOF
# What a user does: copy the bag off the full disk, then reindex it.
cp -r "$W/small/bag" "$W/bag"
umount "$W/small"
"$BIN" reindex "$W/bag"
frames=$("$PY" -c 'import sys, yaml
m = yaml.safe_load(open(sys.argv[1] + "/metadata.yaml"))["rosbag2_bagfile_information"]
print(next(t["message_count"] for t in m["topics_with_message_count"] if t["topic_metadata"]["name"] == "/rigid/poses"))' "$W/bag")
echo "the reindexed bag holds $frames frames"
[ "$frames" -ge 30 ] || { echo "disk_full_test.sh: only $frames frames kept"; exit 1; }
"$PY" tests/ros/check_bag.py "$W/bag" --clock-ticks --frames "$frames" --points "$POINTS" --fields x,y,z,speed --out "$W/last.bin"
echo "disk_full_test.sh: all checks passed"
