"""Reads a fluidrig recording with two independent readers and checks it.

    check_bag.py BAG --frames N --points P --fields x,y,z,speed --out LAST.bin [--killed]

rosbags (rosbag2 reader, its own type store) opens the directory: topics, types, type
hashes, counts, time range, every message decoded. The `mcap` reader with
mcap-ros2-support decodes the clouds from the schema text we wrote. The newest cloud's
x y z go to LAST.bin (float32) with its stamp in LAST.bin.json for the Rust test to
compare with its own run. With --killed the MCAP file has no summary (SIGKILL): rosbags
reads what metadata.yaml counts and the `mcap` stream reader reads up to the last whole
chunk.

Prints `ok: ...` per check and `check_bag: all checks passed` at the end.
"""

import argparse
import json
from pathlib import Path

import numpy as np
import yaml
from mcap.stream_reader import StreamReader
from mcap.records import Message as McapMessage, Channel as McapChannel, Schema as McapSchema
from mcap_ros2._dynamic import generate_dynamic
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from bag_checks import TOPICS, check, verdict


def ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def check_with_rosbags(bag, a, fields, store):
    """The rosbag2 directory through rosbags; returns the last cloud's stamp, x y z, counts."""
    with AnyReader([bag], default_typestore=store) as r:
        conns = {c.topic: c for c in r.connections}
        check(set(conns) == set(TOPICS), f"rosbags: topics {sorted(conns)}")
        for topic, ty in TOPICS.items():
            c = conns.get(topic)
            check(c is not None and c.msgtype == ty, f"rosbags: {topic} is {ty}")
            if c is not None:
                check(c.digest == store.hash_rihs01(ty), f"rosbags: {topic} type hash {c.digest[:20]}... is the type's")
        qos = {c.topic: c.ext.offered_qos_profiles for c in r.connections}
        tl = qos["/tf_static"][0]
        check(len(qos["/tf_static"]) == 1 and tl.durability.name == "TRANSIENT_LOCAL" and tl.depth == 1,
              "rosbags: /tf_static offered transient local, depth 1")
        cl = qos["/fluid/particles"][0]
        check(cl.reliability.name == "RELIABLE" and cl.history.name == "KEEP_LAST" and cl.depth == 2,
              "rosbags: fluid/particles offered reliable, keep last 2")
        counts = {t: 0 for t in TOPICS}
        clock, stamp_is_log, last_cloud = [], [], None
        for c, t, raw in r.messages():
            m = r.deserialize(raw, c.msgtype)
            counts[c.topic] += 1
            if c.topic == "/clock":
                clock.append(ns(m.clock))
                stamp_is_log.append(ns(m.clock) == t)
            elif c.topic in ("/tf", "/tf_static"):
                stamp_is_log.append(all(ns(x.header.stamp) == t for x in m.transforms))
            else:
                stamp_is_log.append(ns(m.header.stamp) == t)
            if c.topic == "/fluid/particles":
                last_cloud = (t, m)
        n = a.frames
        if a.clock_ticks:
            # The node's recording: /clock as it published it, clock_rate ticks a
            # simulated second and one at every frame.
            check(counts["/clock"] >= n, f"rosbags: {counts['/clock']} /clock messages, at least one per frame ({n})")
        else:
            check(counts["/clock"] == n, f"rosbags: {counts['/clock']} /clock messages, one per frame ({n})")
        check(counts["/fluid/particles"] == n and counts["/rigid/poses"] == n and counts["/tf"] == n,
              f"rosbags: one cloud, PoseArray and /tf per frame: {counts}")
        check(counts["/tf_static"] == 1, "rosbags: /tf_static once (the bodies never change)")
        check(all(stamp_is_log), "rosbags: every message's stamp is its log time (simulated time)")
        check(all(b > a_ for a_, b in zip(clock, clock[1:])), "rosbags: /clock strictly increasing")
        # rosbags' end_time is one past the last message.
        check(r.start_time == clock[0] and r.end_time == clock[-1] + 1,
              f"rosbags: time range [{r.start_time}, {r.end_time}) ns is the clock's")
        check(clock[0] == 0, "rosbags: the recording starts at t = 0")
        t_last, m = last_cloud
        check([f.name for f in m.fields] == fields and m.point_step == 4 * len(fields) and m.width == a.points
              and m.height == 1 and len(m.data) == m.width * m.point_step and m.is_dense,
              f"rosbags: cloud layout {[f.name for f in m.fields]}, {m.width} points of {m.point_step} bytes")
        xyz = np.frombuffer(bytes(m.data), dtype=np.float32).reshape(-1, len(fields))[:, :3]
        return t_last, xyz, counts


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bag")
    ap.add_argument("--frames", type=int, required=True, help="frames expected (at least, with --killed)")
    ap.add_argument("--points", type=int, required=True)
    ap.add_argument("--fields", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--killed", action="store_true")
    ap.add_argument("--clock-ticks", action="store_true", help="a node's recording: /clock has its ticks too")
    a = ap.parse_args()
    bag = Path(a.bag)
    fields = a.fields.split(",")
    store = get_typestore(Stores.ROS2_KILTED)

    if not a.killed:
        t_last, rb_xyz, counts = check_with_rosbags(bag, a, fields, store)
    # --- mcap + mcap-ros2-support: the file alone, decoded from our schema text.
    mcap_file = next(bag.glob("*.mcap"))
    schemas, channels, decoders, records = {}, {}, {}, []
    mc_counts = {t: 0 for t in TOPICS}
    clock, last = [], None
    cut_short = None
    with open(mcap_file, "rb") as f:
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                records.append(type(rec).__name__)
                if isinstance(rec, McapSchema):
                    schemas[rec.id] = rec
                elif isinstance(rec, McapChannel):
                    channels[rec.id] = rec
                elif isinstance(rec, McapMessage):
                    ch = channels[rec.channel_id]
                    mc_counts[ch.topic] += 1
                    sc = schemas[ch.schema_id]
                    if sc.id not in decoders:
                        decoders[sc.id] = generate_dynamic(sc.name, sc.data.decode())[sc.name]
                    m = decoders[sc.id](rec.data)
                    if ch.topic == "/fluid/particles":
                        last = (rec.log_time, m)
                    elif ch.topic == "/clock":
                        clock.append(ns(m.clock))
        except Exception as e:  # a file cut short ends in a partial record
            cut_short = f"{type(e).__name__}: {e}"
    n_msgs = sum(mc_counts.values())
    if a.killed:
        # metadata.yaml is rewritten after every closed chunk: it counts what they hold.
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        meta_counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
        check("Footer" not in records, f"mcap: the killed file has no footer (ends: {cut_short or 'after a whole chunk'})")
        check(all(mc_counts[t] >= meta_counts[t] for t in TOPICS),
              f"mcap: every message metadata.yaml counts is readable ({n_msgs} read, {meta['message_count']} counted)")
        check(mc_counts["/clock"] >= a.frames, f"mcap: {mc_counts['/clock']} whole frames readable, at least {a.frames}")
        check(mc_counts["/fluid/particles"] >= mc_counts["/clock"] - 1 and mc_counts["/tf_static"] == 1,
              f"mcap: a cloud per frame: {mc_counts}")
        check(all(b > a_ for a_, b in zip(clock, clock[1:])), "mcap: /clock strictly increasing")
        t_last, m = last
        rb_xyz = np.frombuffer(bytes(m.data), dtype=np.float32).reshape(-1, len(fields))[:, :3]
        check(m.width == a.points and len(rb_xyz) == a.points, f"mcap: the last whole cloud has {m.width} points")
    else:
        check(cut_short is None and records[-1] == "Footer", "mcap: the file ends with a footer")
        check("Metadata" in records, "mcap: a rosbag2 metadata record")
        check(mc_counts == counts, f"mcap: {n_msgs} messages, as rosbags counted")
        for sc in schemas.values():
            check(sc.encoding == "ros2msg", f"mcap: schema {sc.name} is ros2msg")
        t_mc, mc = last
        mc_xyz = np.frombuffer(bytes(mc.data), dtype=np.float32).reshape(-1, len(fields))[:, :3]
        check(t_mc == t_last and np.array_equal(mc_xyz, rb_xyz), "mcap and rosbags decode the same last cloud")

    out = Path(a.out)
    rb_xyz.astype("<f4").tofile(out)
    out.with_suffix(out.suffix + ".json").write_text(json.dumps({"stamp_ns": int(t_last), "points": int(len(rb_xyz))}))
    verdict("check_bag")


if __name__ == "__main__":
    main()
