"""rclpy side of the fault tests (issue 22).

    faults_client.py watch SECONDS OUT.json
        For SECONDS: counts /clock messages and clouds (by wall time) and asks
        get_simulation_state every 0.25 s; writes what it saw to OUT.json (the disk-full
        test reads it: the node goes on publishing and answering after its recording
        stopped, and says so in get_simulation_state's error_message).
    faults_client.py storm CLIENTS CALLS [--pid PID] [--minutes M] [--out OUT.json]
        CLIENTS rclpy nodes, each on its own thread, send CALLS mixed service calls in
        all (spawn and delete above the water, set and get state, get entities, step,
        reset, bad spawns: a NaN origin, a 1e7 m box, broken URDF, a step of 10^12), while
        a subscriber joins and leaves the cloud over and over. Checks that every call is
        answered with a code its service has, that the bad ones are refused with the
        standard's codes, and that every cloud holds the fluid the node started with.
        With --minutes M it repeats for M minutes and reports the node's RSS (--pid).
        Prints `ok: ...` per check and `faults_client: all checks passed`.
"""

import argparse
import json
import os
import random
import statistics
import threading
import time

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2
from simulation_interfaces.msg import Result
from simulation_interfaces.srv import (
    DeleteEntity, GetEntities, GetEntityState, GetSimulationState, ResetSimulation, SetEntityState,
    SpawnEntity, StepSimulation,
)

CUBE = """<robot name="c"><link name="base">
<inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
<collision>{origin}<geometry><box size="{s} {s} {s}"/></geometry></collision></link></robot>"""

OK, NOT_FOUND, INCORRECT_STATE, FAILED = 1, 2, 3, 4
# The codes each service may answer with (simulation_interfaces), besides OK and the
# general ones.
GENERAL = {0, OK, NOT_FOUND, INCORRECT_STATE, FAILED}
OWN = {"spawn_entity": set(range(101, 110)), "set_entity_state": {101}}


def check(cond, what):
    if not cond:
        raise AssertionError(what)
    print("ok:", what.split("\n")[0][:140], flush=True)


def rss_kib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None


def call(cli, req, timeout=60.0):
    fut = cli.call_async(req)
    end = time.monotonic() + timeout
    while not fut.done():
        if time.monotonic() > end:
            return None
        time.sleep(0.002)
    return fut.result()


def watch(a):
    rclpy.init()
    node = Node("fluidrig_fault_watch")
    seen = {"clock": [], "cloud": [], "state": []}
    node.create_subscription(Clock, "/clock", lambda m: seen["clock"].append(time.time()), 10)
    node.create_subscription(PointCloud2, "/fluid/particles", lambda m: seen["cloud"].append(time.time()),
                             QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE))
    cli = node.create_client(GetSimulationState, "/fluidrig/get_simulation_state")
    ex = MultiThreadedExecutor()
    ex.add_node(node)
    threading.Thread(target=ex.spin, daemon=True).start()
    check(cli.wait_for_service(timeout_sec=30.0), "get_simulation_state is served")
    print("watching", flush=True)
    end = time.monotonic() + a.seconds
    unanswered = 0
    while time.monotonic() < end:
        r = call(cli, GetSimulationState.Request(), timeout=5.0)
        if r is None:
            unanswered += 1
        else:
            seen["state"].append((time.time(), r.state.state, r.result.result, r.result.error_message))
        time.sleep(0.25)
    seen["unanswered"] = unanswered
    with open(a.out, "w") as f:
        json.dump(seen, f)
    print(f"faults_client: watched {a.seconds} s: {len(seen['clock'])} clock messages, {len(seen['cloud'])} clouds, "
          f"{len(seen['state'])} answers, {unanswered} unanswered", flush=True)
    ex.shutdown()
    rclpy.shutdown()


class Storm:
    def __init__(self, a):
        self.a = a
        self.lock = threading.Lock()
        self.widths = []          # (wall time, cloud width)
        self.codes = []           # (service, kind, code, seconds)
        self.wrong = []           # what was answered wrongly
        self.unanswered = []
        self.spawn_s = []

    def client(self, k, calls, ex):
        node = Node(f"storm_{k}")
        ex.add_node(node)
        srv = lambda t, n: node.create_client(t, f"/fluidrig/{n}")
        cl = {n: srv(t, n) for n, t in [("spawn_entity", SpawnEntity), ("delete_entity", DeleteEntity),
                                        ("get_entities", GetEntities), ("get_entity_state", GetEntityState),
                                        ("set_entity_state", SetEntityState), ("step_simulation", StepSimulation),
                                        ("reset_simulation", ResetSimulation)]}
        for c in cl.values():
            c.wait_for_service(timeout_sec=30.0)
        rng = random.Random(k)
        mine = []
        for i in range(calls):
            kind = rng.choice(["spawn", "spawn", "delete", "set", "get", "entities", "step", "bad_nan", "bad_big",
                               "bad_text", "bad_steps", "bad_pose", "reset_spawned"])
            name, req, want = None, None, None
            if kind == "spawn":
                # Above the water (ros_test_tank's fills z < 0.1): nothing made way.
                name = f"s{k}_{i}"
                req = SpawnEntity.Request(name=name, resource_string=CUBE.format(origin="", s=0.03))
                req.initial_pose.pose.position.x = 0.03 + 0.03 * (k % 4)
                req.initial_pose.pose.position.y = 0.05 + 0.05 * (k // 4)
                req.initial_pose.pose.position.z = 0.25 + 0.001 * (i % 50)
                svc, want = "spawn_entity", {OK}
            elif kind == "delete":
                name = mine.pop() if mine and rng.random() < 0.7 else f"nobody_{k}_{i}"
                req, svc = DeleteEntity.Request(entity=name), "delete_entity"
                want = {OK, NOT_FOUND}
            elif kind == "set":
                req = SetEntityState.Request(entity=rng.choice(["box", "ghost"]))
                req.state.pose.position.x, req.state.pose.position.y, req.state.pose.position.z = 0.2, 0.08, 0.3
                svc, want = "set_entity_state", {OK, NOT_FOUND}
            elif kind == "get":
                req, svc, want = GetEntityState.Request(entity=rng.choice(["box", "pillar", "ghost"])), "get_entity_state", {OK, NOT_FOUND}
            elif kind == "entities":
                req, svc, want = GetEntities.Request(), "get_entities", {OK}
            elif kind == "step":
                req, svc, want = StepSimulation.Request(steps=rng.randint(1, 3)), "step_simulation", {INCORRECT_STATE, OK}
            elif kind == "bad_nan":
                req = SpawnEntity.Request(name=f"nan_{k}_{i}", resource_string=CUBE.format(origin='<origin xyz="nan 0 0"/>', s=0.03))
                req.initial_pose.pose.position.z = 0.3
                svc, want = "spawn_entity", {106}
            elif kind == "bad_big":
                req = SpawnEntity.Request(name=f"big_{k}_{i}", resource_string=CUBE.format(origin="", s="1e7"))
                req.initial_pose.pose.position.z = 0.3
                svc, want = "spawn_entity", {FAILED}
            elif kind == "bad_text":
                req = SpawnEntity.Request(name=f"t_{k}_{i}", resource_string="<robot name='x'><link")
                svc, want = "spawn_entity", {106}
            elif kind == "bad_pose":
                req = SetEntityState.Request(entity="box")
                req.state.pose.position.x = float("nan")
                svc, want = "set_entity_state", {101}
            elif kind == "bad_steps":
                req, svc, want = StepSimulation.Request(steps=10 ** 12), "step_simulation", {INCORRECT_STATE, FAILED}
            else:
                req = ResetSimulation.Request(scope=ResetSimulation.Request.SCOPE_SPAWNED)
                svc, want = "reset_simulation", {OK}
            t0 = time.monotonic()
            r = call(cl[svc], req)
            dt = time.monotonic() - t0
            if r is None:
                with self.lock:
                    self.unanswered.append((svc, kind))
                continue
            code = r.result.result
            with self.lock:
                self.codes.append((svc, kind, code, dt))
                if code not in GENERAL | OWN.get(svc, set()) or code not in want:
                    self.wrong.append((svc, kind, code, r.result.error_message))
                if kind == "spawn" and code == OK:
                    self.spawn_s.append(dt)
            if kind == "spawn" and code == OK:
                mine.append(r.entity_name)

    def churn(self, ex, stop):
        # A subscriber that joins and leaves the cloud over and over; what it sees while
        # joined is checked too.
        node = Node("storm_churn")
        ex.add_node(node)
        qos = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE)
        joins = 0
        while not stop.is_set():
            sub = node.create_subscription(PointCloud2, "/fluid/particles", self.on_cloud, qos)
            time.sleep(0.3)
            node.destroy_subscription(sub)
            joins += 1
            time.sleep(0.05)
        self.joins = joins

    def on_cloud(self, m):
        with self.lock:
            self.widths.append((time.time(), m.width))


def storm(a):
    rclpy.init()
    s = Storm(a)
    ex = MultiThreadedExecutor(num_threads=4)
    watch_node = Node("storm_watch")
    ex.add_node(watch_node)
    watch_node.create_subscription(PointCloud2, "/fluid/particles", s.on_cloud,
                                   QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE))
    threading.Thread(target=ex.spin, daemon=True).start()
    t_first = time.monotonic() + 30
    while not s.widths and time.monotonic() < t_first:
        time.sleep(0.05)
    check(bool(s.widths), "the cloud arrives")
    fluid = s.widths[-1][1]
    rounds, rss = 0, []
    t_start = time.monotonic()
    end = t_start + 60 * (a.minutes or 0)
    while True:
        if a.pid:
            rss.append((time.monotonic() - t_start, rss_kib(a.pid)))
        stop = threading.Event()
        churn = threading.Thread(target=s.churn, args=(ex, stop))
        churn.start()
        per = a.calls // a.clients
        threads = [threading.Thread(target=s.client, args=(k + 100 * rounds, per, ex)) for k in range(a.clients)]
        t0 = time.monotonic()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        stop.set()
        churn.join()
        rounds += 1
        print(f"round {rounds}: {per * a.clients} calls from {a.clients} clients in {time.monotonic() - t0:.1f} s, "
              f"{s.joins} subscriber joins", flush=True)
        if not a.minutes or time.monotonic() > end:
            break
    time.sleep(1.0)
    n = len(s.codes) + len(s.unanswered)
    check(n == rounds * (a.calls // a.clients) * a.clients, f"{n} calls made")
    check(not s.unanswered, f"every call answered ({len(s.unanswered)} not: {s.unanswered[:5]})")
    check(not s.wrong, f"every answer has its service's code and the expected one ({len(s.wrong)} not: {s.wrong[:5]})")
    by = {}
    for svc, kind, code, dt in s.codes:
        by.setdefault(kind, {}).setdefault(code, 0)
        by[kind][code] += 1
    print("codes by kind:", json.dumps(by, sort_keys=True), flush=True)
    widths = {w for _, w in s.widths}
    check(widths == {fluid}, f"every one of {len(s.widths)} clouds holds the {fluid} fluid particles (widths seen {sorted(widths)[:5]})")
    lat = sorted(s.codes, key=lambda c: c[3])
    q = lambda xs, p: xs[min(len(xs) - 1, int(p * len(xs)))] if xs else float("nan")
    spawns = sorted(s.spawn_s)
    print(f"latency: all calls median {q([c[3] for c in lat], 0.5) * 1e3:.1f} ms, p99 {q([c[3] for c in lat], 0.99) * 1e3:.1f} ms, "
          f"max {lat[-1][3] * 1e3:.1f} ms; spawns ({len(spawns)}) median {q(spawns, 0.5) * 1e3:.1f} ms, "
          f"max {(spawns[-1] if spawns else float('nan')) * 1e3:.1f} ms", flush=True)
    if rss:
        rss.append((time.monotonic() - t_start, rss_kib(a.pid)))
        print("node RSS (s, KiB):", rss, flush=True)
        first = next(r for _, r in rss if r)
        growth = (rss[-1][1] - first) / first
        print(f"node RSS: {first / 1024:.1f} MiB after the first round's start, {rss[-1][1] / 1024:.1f} MiB at the end: "
              f"{100 * growth:+.1f} %", flush=True)
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"rounds": rounds, "codes": by, "rss_kib": rss, "spawn_s": spawns}, f)
    print("faults_client: all checks passed", flush=True)
    os._exit(0)


def main():
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="mode", required=True)
    w = sub.add_parser("watch")
    w.add_argument("seconds", type=float)
    w.add_argument("out")
    st = sub.add_parser("storm")
    st.add_argument("clients", type=int)
    st.add_argument("calls", type=int)
    st.add_argument("--pid", type=int)
    st.add_argument("--minutes", type=float)
    st.add_argument("--out")
    a = p.parse_args()
    watch(a) if a.mode == "watch" else storm(a)


if __name__ == "__main__":
    main()
