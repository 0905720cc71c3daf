"""The node's probe and wrench topics against its report (issue 21). Run by
tests/ros/probe_test.sh inside a private network namespace.

    python probe_client.py listen SECONDS OUT.json
        Subscribes to every probe topic of tests/data/ros_probe_tank.yaml and to
        fluid/wrench while the node is paused, plays it, and writes what arrived.
    python probe_client.py check OUT.json REPORT.json
        Each probe's values arrive as `fluidrig simulate --report` records them for the
        same scene: the same numbers in the same order (the run is deterministic).
"""

import json
import math
import sys
import time


def listen(seconds, out):
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import FluidPressure
    from std_msgs.msg import Float64
    from std_srvs.srv import SetBool

    rclpy.init()
    n = Node("fluidrig_probe_listener")
    got = {}
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)

    def sub(msg_type, name, value):
        got[name] = []
        n.create_subscription(msg_type, f"/probes/{name}", lambda m: got[name].append(value(m)), qos)

    stamp = lambda h: h.stamp.sec + 1e-9 * h.stamp.nanosec
    sub(FluidPressure, "floor", lambda m: [stamp(m.header), m.fluid_pressure])
    sub(FluidPressure, "floor_disc", lambda m: [stamp(m.header), m.fluid_pressure])
    sub(Float64, "height", lambda m: [None, m.data])
    sub(Float64, "front", lambda m: [None, m.data])
    sub(Odometry, "box", lambda m: [stamp(m.header), m.pose.pose.position.z, m.child_frame_id])
    sub(DiagnosticArray, "stats", lambda m: [stamp(m.header), {kv.key: kv.value for kv in m.status[0].values}])
    got["wrench"] = []
    n.create_subscription(WrenchStamped, "/fluid/wrench",
                          lambda m: got["wrench"].append([stamp(m.header), m.header.frame_id, m.wrench.force.z]), qos)
    pause = n.create_client(SetBool, "/fluidrig/pause")
    assert pause.wait_for_service(timeout_sec=30.0), "the node's pause service"
    # Every topic matched before the node plays (probe topics appear at a probe's first
    # sample, which the node takes at the start).
    end = time.monotonic() + 30.0
    while time.monotonic() < end and not all(n.count_publishers(t) for t in
                                              [f"/probes/{p}" for p in ["floor", "floor_disc", "height", "front", "box", "stats"]]
                                              + ["/fluid/wrench"]):
        rclpy.spin_once(n, timeout_sec=0.1)
    time.sleep(1.0)
    fut = pause.call_async(SetBool.Request(data=False))
    rclpy.spin_until_future_complete(n, fut, timeout_sec=10.0)
    assert fut.done() and fut.result().success, "the node plays"
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(n, timeout_sec=0.1)
    with open(out, "w") as f:
        json.dump(got, f)
    import os
    os._exit(0)


def check(out, report):
    with open(out) as f:
        got = json.load(f)
    with open(report) as f:
        rep = {p["name"]: p for p in json.load(f)["probes"]}

    def series(name, pick=lambda v: v):
        p = rep[name]
        return p["t"], [pick(v) for v in p["value"]]

    def same(a, b):
        return a == b or (isinstance(a, float) and isinstance(b, float) and (math.isnan(a) and math.isnan(b)
                                                                            or abs(a - b) <= 1e-9 * max(1.0, abs(b))))

    def aligned(name, values, ref):
        # The node took each probe's t = 0 sample before anyone subscribed (it publishes
        # only to subscribers) and none while paused: the stream is the report's from
        # its second sample on.
        n = min(len(values), len(ref) - 1)
        bad = [k for k in range(n) if not same(values[k], ref[1 + k])]
        assert n >= 20 and not bad, (f"{name}: {n} values compared with the report's from its second, {len(bad)} differ"
                                     f" (first at {bad[:1]}: {[values[k] for k in bad[:1]]} against {[ref[1 + k] for k in bad[:1]]})")
        return n

    for name in ["floor", "floor_disc"]:
        t, v = series(name)
        stamps = [g[0] for g in got[name]]
        vals = [g[1] for g in got[name]]
        n = aligned(name, vals, v)
        assert all(abs(stamps[k] - t[1 + k]) < 1e-9 for k in range(n)), f"{name}: stamps are the report's times"
        print(f"ok: probes/{name} (sensor_msgs/FluidPressure): {n} values and stamps equal the report's")
    for name in ["height", "front"]:
        _, v = series(name)
        n = aligned(name, [g[1] for g in got[name]], v)
        print(f"ok: probes/{name} (std_msgs/Float64): {n} values equal the report's")
    _, z = series("box", lambda b: b["position_m"][2])
    n = aligned("box", [g[1] for g in got["box"]], z)
    assert all(g[2] == "box" for g in got["box"]), "Odometry's child frame is the body"
    print(f"ok: probes/box (nav_msgs/Odometry): {n} heights equal the report's")
    _, mc = series("stats", lambda s: s["mean_compression"])
    n = aligned("stats", [float(g[1]["mean_compression"]) for g in got["stats"]], mc)
    print(f"ok: probes/stats (diagnostic_msgs/DiagnosticArray): {n} mean compressions equal the report's")
    frames = {w[1] for w in got["wrench"]}
    assert frames == {"box", "pillar"}, f"fluid/wrench carries every body, by frame: {frames}"
    print(f"ok: fluid/wrench: {len(got['wrench'])} messages for {sorted(frames)}")
    print("probe_client: all checks passed")


if __name__ == "__main__":
    if sys.argv[1] == "listen":
        listen(float(sys.argv[2]), sys.argv[3])
    else:
        check(sys.argv[2], sys.argv[3])
