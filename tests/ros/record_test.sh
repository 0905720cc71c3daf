#!/usr/bin/env bash
# The node records while an rclpy subscriber listens (every message it got is in the
# bag byte for byte; SIGINT closes the bag), then `fluidrig replay` plays a recording to
# an rclpy subscriber (everything arrives, in order, byte for byte, /clock increasing).
# Runs inside tests/ros/in_netns.sh (only loopback exists).
#   tests/ros/record_test.sh FLUIDRIG VENV WORKDIR SIM_BAG POINTS
set -euo pipefail
BIN=$1 VENV=$2 W=$3 SIM_BAG=$4 POINTS=$5
cd "$(dirname "$0")/../.."
# shellcheck disable=SC1091
source "$VENV/env.sh"
PY="$VENV/bin/python"
export FLUIDRIG_LOOPBACK_ONLY=1
mkdir -p "$W"

# shellcheck source=lib.sh
source tests/ros/lib.sh
frames_of() { "$PY" -c 'import sys, yaml
m = yaml.safe_load(open(sys.argv[1] + "/metadata.yaml"))["rosbag2_bagfile_information"]
print(next(t["message_count"] for t in m["topics_with_message_count"] if t["topic_metadata"]["name"] == "/rigid/poses"))' "$1"; }

echo "== run --record with a live subscriber"
"$PY" tests/ros/bag_client.py listen "$W/live.json" --idle 4 > "$W/listen_live.log" 2>&1 &
L=$!
wait_for "$W/listen_live.log" listening 60
"$BIN" run config/scenes/ros_test_tank.yaml --record "$W/live_bag" > "$W/node.log" 2>&1 &
N=$!
wait_for "$W/node.log" "recording to" 60
sleep 8
kill -INT "$N"
rc=0; wait "$N" || rc=$?
cat "$W/node.log"
[ "$rc" = 0 ] || { echo "record_test.sh: the node exited $rc after SIGINT"; exit 1; }
grep -q "recorded .* frames" "$W/node.log" || { echo "record_test.sh: the node did not report the recording"; exit 1; }
wait "$L"; cat "$W/listen_live.log"
"$PY" tests/ros/check_bag.py "$W/live_bag" --clock-ticks --frames "$(frames_of "$W/live_bag")" --points "$POINTS" \
    --fields x,y,z,speed --out "$W/live_last.bin"
"$PY" tests/ros/bag_client.py compare "$W/live_bag" "$W/live.json" --live --min-frames 10

echo "== replay"
"$PY" tests/ros/bag_client.py listen "$W/replay.json" --idle 4 > "$W/listen_replay.log" 2>&1 &
L=$!
wait_for "$W/listen_replay.log" listening 60
rc=0; "$BIN" replay "$SIM_BAG" --rate 2 --delay 3 || rc=$?
[ "$rc" = 0 ] || { echo "record_test.sh: replay exited $rc"; exit 1; }
wait "$L"; cat "$W/listen_replay.log"
"$PY" tests/ros/bag_client.py compare "$SIM_BAG" "$W/replay.json" --replay

echo "== replay --start 0.25 of the lone .mcap file (QoS from its channels; the latched /tf_static from before the start comes first)"
"$PY" tests/ros/bag_client.py listen "$W/replay_start.json" --idle 4 > "$W/listen_start.log" 2>&1 &
L=$!
wait_for "$W/listen_start.log" listening 60
rc=0; "$BIN" replay "$(ls "$SIM_BAG"/*.mcap)" --rate 4 --start 0.25 --delay 3 || rc=$?
[ "$rc" = 0 ] || { echo "record_test.sh: replay --start exited $rc"; exit 1; }
wait "$L"; cat "$W/listen_start.log"
"$PY" tests/ros/bag_client.py compare "$SIM_BAG" "$W/replay_start.json" --replay --start 0.25
echo "== replay --loop, stopped by SIGINT"
"$PY" tests/ros/bag_client.py listen "$W/replay_loop.json" --idle 3 > "$W/listen_loop.log" 2>&1 &
L=$!
wait_for "$W/listen_loop.log" listening 60
"$BIN" replay "$SIM_BAG" --rate 2 --loop --delay 3 > "$W/replay_loop.log" 2>&1 &
R=$!
# 3 s of discovery, then about twelve rounds of the 0.5 s bag at rate 2 (0.25 s each).
sleep 6
kill -INT "$R"
rc=0; wait "$R" || rc=$?
cat "$W/replay_loop.log"
[ "$rc" = 0 ] || { echo "record_test.sh: replay --loop exited $rc after SIGINT"; exit 1; }
wait "$L"; cat "$W/listen_loop.log"
"$PY" tests/ros/bag_client.py compare "$SIM_BAG" "$W/replay_loop.json" --loop

echo "== replay of a bag rosbags wrote (std_msgs/String, no /clock)"
"$PY" - "$W/foreign_bag" <<'PYEOF'
import sys
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
store = get_typestore(Stores.ROS2_KILTED)
String = store.types["std_msgs/msg/String"]
with Writer(sys.argv[1], version=9, storage_plugin=StoragePlugin.MCAP) as w:
    c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
    for k in range(6):
        w.write(c, 1_000_000_000 + k * 50_000_000, store.serialize_cdr(String(data=f"hello {k}" * (k + 1)), "std_msgs/msg/String"))
PYEOF
"$PY" tests/ros/bag_client.py listen "$W/foreign.json" --idle 4 --topics /chatter:std_msgs/msg/String,/clock:rosgraph_msgs/msg/Clock \
    > "$W/listen_foreign.log" 2>&1 &
L=$!
wait_for "$W/listen_foreign.log" listening 60
rc=0; "$BIN" replay "$W/foreign_bag" --delay 3 || rc=$?
[ "$rc" = 0 ] || { echo "record_test.sh: replay of the rosbags bag exited $rc"; exit 1; }
wait "$L"; cat "$W/listen_foreign.log"
"$PY" tests/ros/bag_client.py compare "$W/foreign_bag" "$W/foreign.json" --foreign
echo "record_test.sh: all runs passed"
