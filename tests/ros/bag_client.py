"""rclpy side of the recording tests: listen to fluidrig's topics as raw bytes, then
compare what arrived with a recording.

    bag_client.py listen OUT.json [--idle S] [--timeout S] [--topics NAME:TYPE,...]
        Subscribes (raw CDR) to /clock, fluid/particles, rigid/poses, /tf, /tf_static;
        prints `listening` once subscribed and stops when nothing came for S seconds
        after the first message. Writes every message (topic, hex bytes) to OUT.json.
    bag_client.py compare BAG OUT.json --live|--replay|--loop|--foreign [--min-frames N] [--start S]
        --live: every message the node published is in the bag, byte for byte (the
        recording holds the bytes the node sends), at least N frames of it arrived.
        --replay: the replay delivered the bag, every message in order, byte for byte,
        with a strictly increasing /clock; with --start S, from S seconds on, after the
        newest /tf_static from before S.
        --loop: `replay --loop` stopped by SIGINT: the bag over and over, /clock going
        back at each new round.
        --foreign: a bag another tool wrote, without /clock: its topics as recorded and
        one synthesized /clock tick per log time.

Prints `ok: ...` per check and `bag_client: all checks passed`.
"""

import argparse
import json
import os
import time

from bag_checks import TOPICS, check, verdict


def message_class(ros_type):
    import importlib
    pkg, _, name = ros_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def listen(a):
    import rclpy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    topics = dict(t.split(":", 1) for t in a.topics.split(",")) if a.topics else TOPICS
    types = {t: message_class(ty) for t, ty in topics.items()}
    rclpy.init()
    node = rclpy.create_node("bag_listener")
    got, first, last = [], [None], [time.monotonic()]

    def on(topic):
        def cb(raw):
            got.append((topic, bytes(raw).hex()))
            now = time.monotonic()
            first[0] = first[0] or now
            last[0] = now
        return cb

    subs = []
    for topic, ty in types.items():
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200, reliability=ReliabilityPolicy.RELIABLE,
                         durability=(DurabilityPolicy.TRANSIENT_LOCAL if topic == "/tf_static"
                                     else DurabilityPolicy.VOLATILE))
        subs.append(node.create_subscription(ty, topic, on(topic), qos, raw=True))
    print("listening", flush=True)
    start = time.monotonic()
    while time.monotonic() - start < a.timeout:
        rclpy.spin_once(node, timeout_sec=0.05)
        if first[0] is not None and time.monotonic() - last[0] > a.idle:
            break
    with open(a.out, "w") as f:
        json.dump(got, f)
    counts = {t: sum(1 for x, _ in got if x == t) for t in topics}
    print(f"received {len(got)} messages: {counts}", flush=True)
    node.destroy_node()
    # rclpy 9 can abort at interpreter exit while the executor winds down.
    os._exit(0)


def bag_messages(bag):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    out = []
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_KILTED)) as r:
        for c, t, raw in r.messages():
            out.append((c.topic, bytes(raw).hex(), t))
    return out


def compare(a):
    from pathlib import Path
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_KILTED)
    bag = bag_messages(Path(a.bag))
    got = [tuple(x) for x in json.load(open(a.got))]
    start_ns = round(a.start * 1e9) + (bag[0][2] if bag else 0)
    per_bag = {t: [h for x, h, log in bag if x == t and log >= start_ns] for t in TOPICS}
    # `replay --start` first sends the newest latched message from before the start.
    before = [h for x, h, log in bag if x == "/tf_static" and log < start_ns]
    if before and not a.live:
        per_bag["/tf_static"] = before[-1:] + per_bag["/tf_static"]
    per_got = {t: [h for x, h in got if x == t] for t in TOPICS}
    clocks = [store.deserialize_cdr(bytes.fromhex(h), TOPICS["/clock"]).clock for h in per_got["/clock"]]
    clock_ns = [c.sec * 1_000_000_000 + c.nanosec for c in clocks]
    if a.looping:
        # `replay --loop`, stopped by SIGINT: the bag over and over, cut anywhere.
        for t in TOPICS:
            reps = len(per_got[t]) // max(len(per_bag[t]), 1) + 1
            check(per_got[t] == (per_bag[t] * reps)[:len(per_got[t])],
                  f"loop {t}: {len(per_got[t])} messages, the {len(per_bag[t])} recorded ones over and over")
        jumps = sum(1 for x, b in zip(clock_ns, clock_ns[1:]) if b < x)
        check(len(per_got["/clock"]) > len(per_bag["/clock"]) and jumps >= 1,
              f"loop: /clock went round {jumps} times ({len(clock_ns)} ticks, {len(per_bag['/clock'])} recorded)")
    elif a.foreign:
        # A bag without /clock: every topic as recorded, and a /clock tick per log time.
        topics = sorted({x for x, _, _ in bag})
        for t in topics:
            # RTPS pads every payload to 4 bytes and the receiver keeps the padding: a bag
            # written without it (rosbags) arrives as its bytes plus up to 3 zeros.
            mine = [h + "00" * (-(len(h) // 2) % 4) for x, h, _ in bag if x == t]
            theirs = [h for x, h in got if x == t]
            check(theirs == mine, f"replay {t}: {len(theirs)} of {len(mine)} messages, in order, byte for byte "
                                  "(plus the wire's padding to 4)")
        logs = sorted({log for _, _, log in bag})
        check(clock_ns == logs, f"replay: a /clock tick at each of the {len(logs)} log times ({len(clock_ns)} received)")
    elif a.live:
        for t in TOPICS:
            recorded = set(per_bag[t])
            missing = [h for h in per_got[t] if h not in recorded]
            check(not missing, f"live {t}: all {len(per_got[t])} published messages are in the bag byte for byte "
                               f"({len(per_bag[t])} recorded)")
        check(len(per_got["/clock"]) >= a.min_frames and len(per_got["/fluid/particles"]) >= a.min_frames,
              f"live: {len(per_got['/clock'])} frames received, at least {a.min_frames}")
    else:
        for t in TOPICS:
            check(per_got[t] == per_bag[t], f"replay {t}: {len(per_got[t])} messages received of "
                                            f"{len(per_bag[t])} recorded, in order, byte for byte")
        check(len(clock_ns) > 1 and all(b > x for x, b in zip(clock_ns, clock_ns[1:])),
              f"replay: /clock strictly increasing over {len(clock_ns)} ticks "
              f"({clock_ns[0] if clock_ns else '-'} .. {clock_ns[-1] if clock_ns else '-'} ns)")
        cloud = store.deserialize_cdr(bytes.fromhex(per_got["/fluid/particles"][-1]), TOPICS["/fluid/particles"])
        check(cloud.width > 0 and len(cloud.data) == cloud.width * cloud.point_step,
              f"replay: the last cloud decodes ({cloud.width} points)")
    verdict("bag_client")


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    lp = sub.add_parser("listen")
    lp.add_argument("out")
    lp.add_argument("--idle", type=float, default=3.0)
    lp.add_argument("--timeout", type=float, default=90.0)
    lp.add_argument("--topics", default="", help="NAME:pkg/msg/Type,... instead of fluidrig's five")
    cp = sub.add_parser("compare")
    cp.add_argument("bag")
    cp.add_argument("got")
    mode = cp.add_mutually_exclusive_group(required=True)
    mode.add_argument("--live", action="store_true")
    mode.add_argument("--replay", action="store_true")
    mode.add_argument("--foreign", action="store_true")
    mode.add_argument("--loop", dest="looping", action="store_true")
    cp.add_argument("--min-frames", type=int, default=10)
    cp.add_argument("--start", type=float, default=0.0, help="the replay's --start")
    a = ap.parse_args()
    listen(a) if a.cmd == "listen" else compare(a)


if __name__ == "__main__":
    main()
