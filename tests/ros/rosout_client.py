"""What the node says on /rosout (issue 21). Run by tests/ros/rosout_test.sh inside a
private network namespace.

    python rosout_client.py listen SECONDS OUT.json   # joins after the node started
    python rosout_client.py check INFO.json WARN.json

`listen` subscribes as rqt_console does (reliable, transient local: what was said
before it joined comes too) and writes every line from the node's logger `fluidrig`.
`check` asserts: at the default level the startup line arrives at INFO; with
`--log-level warn` nothing below WARN does, and the command line's warning (said
before the node existed) does.
"""

import json
import sys
import time


def listen(seconds, out):
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, DurabilityPolicy, ReliabilityPolicy, HistoryPolicy
    from rcl_interfaces.msg import Log

    rclpy.init()
    n = Node("fluidrig_rosout_listener")
    got = []
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
    n.create_subscription(Log, "/rosout", lambda m: got.append((m.name, m.level, m.msg)), qos)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(n, timeout_sec=0.1)
    with open(out, "w") as f:
        json.dump([g for g in got if g[0] == "fluidrig"], f)
    import os
    os._exit(0)


def check(info_path, warn_path):
    def load(p):
        with open(p) as f:
            return json.load(f)
    info, warn = load(info_path), load(warn_path)
    start = [m for m in info if "on ROS domain" in m[2]]
    assert start and start[0][1] == 20, f"the startup line at INFO (20) on /rosout: {info[:5]}"
    print("ok: the startup line arrives on /rosout at INFO:", start[0][2][:80])
    below = [m for m in warn if m[1] < 30]
    assert not below, f"nothing below WARN with --log-level warn: {below[:3]}"
    early = [m for m in warn if m[1] == 30 and "unknown parameter" in m[2]]
    assert early, f"the command line's warning arrives at WARN (30): {warn[:5]}"
    print(f"ok: with --log-level warn, {len(warn)} lines, none below WARN; the early warning among them")
    print("rosout_client: all checks passed")


if __name__ == "__main__":
    if sys.argv[1] == "listen":
        listen(float(sys.argv[2]), sys.argv[3])
    else:
        check(sys.argv[2], sys.argv[3])
