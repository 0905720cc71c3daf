"""What the recording checks share: fluidrig's recorded topics and the `ok:` / `FAIL:` lines."""

import sys

TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/fluid/particles": "sensor_msgs/msg/PointCloud2",
    "/rigid/poses": "geometry_msgs/msg/PoseArray",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
}
failures = []


def check(cond, what):
    print(("ok: " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)


def verdict(name):
    """Prints the outcome and exits 1 if a check failed."""
    if failures:
        print(f"{name}: {len(failures)} checks failed", flush=True)
        sys.exit(1)
    print(f"{name}: all checks passed", flush=True)
