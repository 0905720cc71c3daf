"""Receives fluid/particles for a while and reports the rate, the gaps and the bytes.

    python throughput.py SECONDS EXPECTED_HZ
Prints one JSON line: messages, points per message, mean rate, largest interval,
intervals over 1.5 / EXPECTED_HZ, MB/s, p50 of (receive wall time - previous receive).
"""
import json
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

secs, hz = float(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = Node("throughput_probe")
arrivals, sizes, widths = [], [], []
node.create_subscription(PointCloud2, "/fluid/particles",
                         lambda m: (arrivals.append(time.monotonic()), sizes.append(len(m.data)), widths.append(m.width)),
                         QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE))
end = None
while True:
    rclpy.spin_once(node, timeout_sec=0.05)
    if arrivals and end is None:
        end = arrivals[0] + secs
    if end is not None and time.monotonic() > end:
        break
iv = [b - a for a, b in zip(arrivals, arrivals[1:])]
span = arrivals[-1] - arrivals[0] if len(arrivals) > 1 else float("nan")
print(json.dumps({
    "messages": len(arrivals),
    "points_per_message": max(widths) if widths else 0,
    "rate_hz": (len(arrivals) - 1) / span if len(arrivals) > 1 else 0.0,
    "max_interval_s": max(iv) if iv else None,
    "gaps_over_1.5_periods": sum(i > 1.5 / hz for i in iv),
    "mb_per_s": sum(sizes) / span / 1e6 if len(arrivals) > 1 else 0.0,
}), flush=True)
import os
os._exit(0)
