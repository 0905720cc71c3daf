"""rclpy side of the fault tests (issue 22).

    faults_client.py watch SECONDS OUT.json
        For SECONDS: counts /clock messages and clouds (by wall time) and asks
        get_simulation_state every 0.25 s; writes what it saw to OUT.json (the disk-full
        test reads it: the node goes on publishing and answering after its recording
        stopped, and says so in get_simulation_state's error_message).
    faults_client.py storm CLIENTS CALLS [--pid PID] [--minutes M] [--spawn-at X,Y,Z] [--cube S] [--clean]
                           [--out OUT.json]
        CLIENTS rclpy nodes, each in a process of its own, send CALLS mixed service calls in
        all (spawn and delete above the water, set and get state, get entities, step,
        reset, bad spawns: a NaN origin, a 1e7 m box, broken URDF, a step of 10^12), while
        a subscriber joins and leaves the cloud over and over. Checks that every call is
        answered with a code its service has, that the bad ones are refused with the
        standard's codes, and that every cloud holds the fluid the node started with.
        With --minutes M it repeats for M minutes and reports the node's RSS (--pid); a
        client process that crashed before writing its results is reported and its calls
        left out (in one round it fails the test).
        The clients end as killed processes do; with --clean as ROS processes should
        (rclpy shut down).
        Prints `ok: ...` per check and `faults_client: all checks passed`.
    faults_client.py stall SECONDS OUT.json
        A subscriber of the node's reliable streams (/clock, the cloud, /tf, the poses)
        in a process of its own is stopped (SIGSTOP) for SECONDS, so it acknowledges
        nothing, as a hung or suspended program would; meanwhile this client asks
        get_simulation_state every 0.1 s and counts /clock and the clouds. Writes each
        call's latency (before, during, after the stall) to OUT.json.
"""

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from geometry_msgs.msg import PoseArray
from sensor_msgs.msg import PointCloud2
from tf2_msgs.msg import TFMessage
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


def call(cli, req, timeout=30.0):
    fut = cli.call_async(req)
    end = time.monotonic() + timeout
    while not fut.done():
        if time.monotonic() > end:
            return None
        time.sleep(0.002)
    return fut.result()


def watching(name, clocks, clouds, now):
    """A node NAME that appends the now() of each /clock message and cloud to CLOCKS
    and CLOUDS, spun on a thread of its own; returns its get_simulation_state client,
    once the service is there."""
    rclpy.init()
    node = Node(name)
    node.create_subscription(Clock, "/clock", lambda m: clocks.append(now()), 10)
    node.create_subscription(PointCloud2, "/fluid/particles", lambda m: clouds.append(now()),
                             QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE))
    cli = node.create_client(GetSimulationState, "/fluidrig/get_simulation_state")
    ex = MultiThreadedExecutor()
    ex.add_node(node)
    threading.Thread(target=ex.spin, daemon=True).start()
    check(cli.wait_for_service(timeout_sec=30.0), "get_simulation_state is served")
    return cli


def watch(a):
    seen = {"clock": [], "cloud": [], "state": []}
    cli = watching("fluidrig_fault_watch", seen["clock"], seen["cloud"], time.time)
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
    # Shutting rclpy down beside the spinning executor thread was seen to abort
    # ("terminate called without an active exception"); everything is written.
    os._exit(0)


def stalled_subscriber(a):
    """Subscribes to the node's reliable streams, says `ready` once a cloud came, then
    reads on until its parent stops it (SIGSTOP) and kills it."""
    rclpy.init()
    node = Node("fluidrig_stalled_subscriber")
    clouds = []
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(Clock, "/clock", lambda _m: None, reliable)
    node.create_subscription(PointCloud2, "/fluid/particles", lambda _m: clouds.append(1), reliable)
    node.create_subscription(TFMessage, "/tf", lambda _m: None, reliable)
    node.create_subscription(PoseArray, "/rigid/poses", lambda _m: None, reliable)
    while not clouds:
        rclpy.spin_once(node, timeout_sec=0.05)
    print("ready", flush=True)
    while True:
        rclpy.spin_once(node, timeout_sec=0.05)


def stall(a):
    clocks, clouds = [], []
    cli = watching("fluidrig_stall_watch", clocks, clouds, time.monotonic)
    while call(cli, GetSimulationState.Request(), timeout=5.0) is None:
        pass
    sub = subprocess.Popen([sys.executable, __file__, "stalled-subscriber"], stdout=subprocess.PIPE, text=True)
    check(sub.stdout.readline().strip() == "ready", "the subscriber to be stopped receives the cloud")
    calls = []  # (phase, seconds since the stop, latency or None)

    def ask(phase, seconds, t0):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            t = time.monotonic()
            r = call(cli, GetSimulationState.Request(), timeout=5.0)
            calls.append((phase, round(t - t0, 3), None if r is None else time.monotonic() - t))
            time.sleep(0.1)

    t0 = time.monotonic()
    ask("before", 3.0, t0)
    t_stop = time.monotonic()
    os.kill(sub.pid, signal.SIGSTOP)
    ask("stalled", a.seconds, t_stop)
    t_kill = time.monotonic()
    sub.kill()
    sub.wait()
    ask("after", 3.0, t_stop)
    rate = lambda ts, lo, hi: sum(lo <= t < hi for t in ts) / (hi - lo)
    out = {"calls": calls,
           "clock_hz": {"before": rate(clocks, t0, t_stop), "stalled": rate(clocks, t_stop, t_kill)},
           "cloud_hz": {"before": rate(clouds, t0, t_stop), "stalled": rate(clouds, t_stop, t_kill)}}
    with open(a.out, "w") as f:
        json.dump(out, f)
    for phase in ("before", "stalled", "after"):
        lat = sorted(c[2] for c in calls if c[0] == phase and c[2] is not None)
        lost = sum(1 for c in calls if c[0] == phase and c[2] is None)
        print(f"{phase}: {len(lat)} answered, {lost} unanswered in 5 s; latency median "
              f"{1e3 * lat[len(lat) // 2] if lat else float('nan'):.1f} ms, max {1e3 * lat[-1] if lat else float('nan'):.1f} ms",
              flush=True)
    print(f"/clock {out['clock_hz']['before']:.1f} Hz before, {out['clock_hz']['stalled']:.1f} Hz stalled; "
          f"clouds {out['cloud_hz']['before']:.1f} Hz before, {out['cloud_hz']['stalled']:.1f} Hz stalled", flush=True)
    os._exit(0)


def storm_client(a):
    """One storm client (a process of its own): CALLS mixed calls, what came back to OUT."""
    rclpy.init()
    k = a.k
    node = Node(f"storm_{k}")
    srv = lambda t, n: node.create_client(t, f"/fluidrig/{n}")
    cl = {n: srv(t, n) for n, t in [("spawn_entity", SpawnEntity), ("delete_entity", DeleteEntity),
                                    ("get_entities", GetEntities), ("get_entity_state", GetEntityState),
                                    ("set_entity_state", SetEntityState), ("step_simulation", StepSimulation),
                                    ("reset_simulation", ResetSimulation)]}
    for c in cl.values():
        c.wait_for_service(timeout_sec=30.0)
    # A new client's first reply can be lost while discovery is still matching the
    # server's reply writer with this client's reader (wait_for_service sees only the
    # request side; seen here as 2 unanswered of 90,000 calls in a soak, each the first
    # of a fresh process). So each client first asks until one answer comes back; every
    # storm call after that must be answered.
    t_warm = time.monotonic()
    for _ in range(6):
        fut = cl["get_entities"].call_async(GetEntities.Request())
        rclpy.spin_until_future_complete(node, fut, timeout_sec=5.0)
        if fut.done():
            break
    warm_s = time.monotonic() - t_warm
    rng = random.Random(k)
    mine, codes, wrong, unanswered = [], [], [], []
    for i in range(a.calls):
        kind = rng.choice(["spawn", "spawn", "delete", "set", "get", "entities", "step", "bad_nan", "bad_big",
                           "bad_text", "bad_steps", "bad_pose", "reset_spawned"])
        if kind == "spawn":
            # Above the water (ros_test_tank's column ends at z = 0.2): nothing makes way.
            req = SpawnEntity.Request(name=f"s{k}_{i}", resource_string=CUBE.format(origin="", s=a.cube))
            x, y, z = a.spawn_at
            req.initial_pose.pose.position.x = x + 0.03 * (k % 4)
            req.initial_pose.pose.position.y = y + 0.05 * ((k // 4) % 2)
            req.initial_pose.pose.position.z = z + 0.001 * (i % 50)
            svc, want = "spawn_entity", {OK}
        elif kind == "delete":
            name = mine.pop() if mine and rng.random() < 0.7 else f"nobody_{k}_{i}"
            req, svc, want = DeleteEntity.Request(entity=name), "delete_entity", {OK, NOT_FOUND}
        elif kind == "set":
            req = SetEntityState.Request(entity=rng.choice(["box", "ghost"]))
            req.state.pose.position.x, req.state.pose.position.y, req.state.pose.position.z = 0.2, 0.08, 0.3
            svc, want = "set_entity_state", {OK, NOT_FOUND}
        elif kind == "get":
            req = GetEntityState.Request(entity=rng.choice(["box", "pillar", "ghost"]))
            svc, want = "get_entity_state", {OK, NOT_FOUND}
        elif kind == "entities":
            req, svc, want = GetEntities.Request(), "get_entities", {OK}
        elif kind == "step":
            req, svc, want = StepSimulation.Request(steps=rng.randint(1, 3)), "step_simulation", {INCORRECT_STATE, OK}
        elif kind == "bad_nan":
            req = SpawnEntity.Request(name=f"nan_{k}_{i}", resource_string=CUBE.format(origin='<origin xyz="nan 0 0"/>', s=a.cube))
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
        fut = cl[svc].call_async(req)
        rclpy.spin_until_future_complete(node, fut, timeout_sec=30.0)
        dt = time.monotonic() - t0
        if not fut.done():
            unanswered.append((svc, kind, i))
            continue
        r = fut.result()
        code = r.result.result
        codes.append((svc, kind, code, dt))
        if code not in GENERAL | OWN.get(svc, set()) or code not in want:
            wrong.append((svc, kind, code, r.result.error_message))
        if kind == "spawn" and code == OK:
            mine.append(r.entity_name)
    with open(a.out, "w") as f:
        json.dump({"codes": codes, "wrong": wrong, "unanswered": unanswered, "warm_s": warm_s}, f)
    leave(node, 0, a.clean)


def leave(node, code, clean):
    """Ends this client process with CODE: by default at once, as a killed process
    would (the node waits out the participant's lease); with CLEAN as a well-behaved
    ROS process, the node destroyed and rclpy shut down, so that Fast DDS announces the
    participant's end. That teardown is not dependable: it was seen to spin for minutes
    holding the GIL (in DomainParticipant::set_listener, under rcl_node_fini), so that
    no Python timer could end it (SIGALRM's default action does, after 10 s: exit
    status HUNG), and to crash (SIGSEGV, CRASHED), which is why it is not the default."""
    if clean:
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.alarm(10)
        node.destroy_node()
        rclpy.shutdown()
    os._exit(code)


# A client ended by SIGALRM (its rclpy shutdown hung) or by SIGSEGV at its end (see
# leave), after its work.
HUNG, CRASHED = -signal.SIGALRM, -signal.SIGSEGV
TEARDOWN = (HUNG, CRASHED)


def churn(a):
    rclpy.init()
    joins, clouds, wrong = 0, 0, []
    qos = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE)
    while not os.path.exists(a.stop):
        node = Node(f"storm_churn_{joins}")
        got = []
        sub = node.create_subscription(PointCloud2, "/fluid/particles", lambda m: got.append(m.width), qos)
        end = time.monotonic() + 0.4
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        node.destroy_subscription(sub)
        node.destroy_node()
        joins += 1
        clouds += len(got)
        wrong += [w for w in got if w != a.fluid]
    print(f"{joins} joins, {clouds} clouds seen, {len(wrong)} not of {a.fluid} points", flush=True)
    leave(Node("storm_churn_end"), 1 if wrong else 0, a.clean)


def storm(a):
    rclpy.init()
    widths = []
    watch_node = Node("storm_watch")
    watch_node.create_subscription(PointCloud2, "/fluid/particles", lambda m: widths.append(m.width),
                                   QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE))
    ex = MultiThreadedExecutor(num_threads=2)
    ex.add_node(watch_node)
    threading.Thread(target=ex.spin, daemon=True).start()
    t_first = time.monotonic() + 30
    while not widths and time.monotonic() < t_first:
        time.sleep(0.05)
    check(bool(widths), "the cloud arrives")
    fluid = widths[-1]
    rounds, rss, codes, wrong, unanswered, warm, hung = 0, [], [], [], [], [], 0
    # Soak only: clients that crashed (rclpy) before writing their results, whose calls
    # are not known; in one round such a client fails the test.
    lost_clients = []
    t_start = time.monotonic()
    end = t_start + 60 * (a.minutes or 0)
    tmp = tempfile.mkdtemp()
    per = a.calls // a.clients
    samples = []  # the node's RSS every 10 s, through the rounds too
    if a.pid:
        def sample():
            while True:
                samples.append((round(time.monotonic() - t_start, 1), rss_kib(a.pid)))
                time.sleep(10.0)
        threading.Thread(target=sample, daemon=True).start()
    while True:
        if a.pid:
            rss.append((round(time.monotonic() - t_start, 1), rss_kib(a.pid)))
        # A subscriber that joins and leaves the cloud over and over, and the clients:
        # each a process of its own.
        stop = os.path.join(tmp, f"stop{rounds}")
        how = ["--clean"] if a.clean else []
        churn = subprocess.Popen([sys.executable, __file__, "churn", str(fluid), stop] + how, stdout=subprocess.PIPE,
                                 text=True) if not a.no_churn else None
        outs = [os.path.join(tmp, f"r{rounds}_c{k}.json") for k in range(a.clients)]
        t0 = time.monotonic()
        at = ",".join(map(str, a.spawn_at))
        procs = [subprocess.Popen([sys.executable, __file__, "storm-client", str(k + 100 * rounds), str(per), outs[k],
                                   "--spawn-at", at, "--cube", str(a.cube)] + how) for k in range(a.clients)]
        rcs = [p.wait() for p in procs]
        open(stop, "w").close()
        out, _ = churn.communicate(timeout=30) if churn else ("none", None)
        rounds += 1
        node_rss = f"; node RSS {rss_kib(a.pid) / 1024:.1f} MiB" if a.pid else ""
        print(f"round {rounds}: {per * a.clients} calls from {a.clients} clients in {time.monotonic() - t0:.1f} s; "
              f"churn: {out.strip()}{node_rss}", flush=True)
        # A teardown that hung or crashed came after the client's work (its results are
        # read below: a client that did not write them fails); it is counted, and any
        # other status fails. Even os._exit was seen to end in SIGSEGV (1 of 160 clients).
        rc_churn = churn.returncode if churn else 0
        hung += sum(rc in TEARDOWN for rc in rcs + [rc_churn])
        check(all(rc == 0 or rc in TEARDOWN for rc in rcs), f"every client ran to its end: exit codes {rcs}")
        check(rc_churn == 0 or (rc_churn in TEARDOWN and " 0 not of" in out),
              "the joining and leaving subscriber saw the whole fluid every time")
        for o, rc in zip(outs, rcs):
            if a.minutes and rc in TEARDOWN and not os.path.exists(o):
                lost_clients.append((rounds, rc))
                continue
            with open(o) as f:
                r = json.load(f)
            codes += r["codes"]
            wrong += r["wrong"]
            unanswered += r["unanswered"]
            warm.append(r["warm_s"])
        if not a.minutes or time.monotonic() > end:
            break
    time.sleep(1.0)
    n = len(codes) + len(unanswered)
    if lost_clients:
        print(f"{len(lost_clients)} client processes crashed before writing their results (round, exit status): "
              f"{lost_clients}; their calls are not counted", flush=True)
    check(n == (rounds * a.clients - len(lost_clients)) * per, f"{n} calls made")
    check(not unanswered, f"every call answered ({len(unanswered)} not (service, kind, index): {unanswered[:5]})")
    print(f"{hung} client processes hung (ended by SIGALRM after 10 s) or crashed at their end", flush=True)
    slow_warm = [w for w in warm if w > 1.0]
    print(f"first answers: {len(slow_warm)} of {len(warm)} clients waited over 1 s for theirs (max {max(warm):.1f} s)",
          flush=True)
    check(not wrong, f"every answer has its service's code and the expected one ({len(wrong)} not: {wrong[:5]})")
    by = {}
    for svc, kind, code, dt in codes:
        by.setdefault(kind, {}).setdefault(str(code), 0)
        by[kind][str(code)] += 1
    print("codes by kind:", json.dumps(by, sort_keys=True), flush=True)
    seen = set(widths)
    check(seen == {fluid}, f"every one of {len(widths)} clouds holds the {fluid} fluid particles (seen {sorted(seen)[:5]})")
    q = lambda xs, p: xs[min(len(xs) - 1, int(p * len(xs)))] if xs else float("nan")
    lat = sorted(c[3] for c in codes)
    slow = max(codes, key=lambda c: c[3])
    spawns = sorted(c[3] for c in codes if c[1] == "spawn" and c[2] == OK)
    print(f"latency: {len(lat)} calls, median {q(lat, 0.5) * 1e3:.1f} ms, p99 {q(lat, 0.99) * 1e3:.1f} ms, "
          f"max {lat[-1] * 1e3:.1f} ms; {len(spawns)} spawns, median {q(spawns, 0.5) * 1e3:.1f} ms, "
          f"p99 {q(spawns, 0.99) * 1e3:.1f} ms, max {(spawns[-1] if spawns else float('nan')) * 1e3:.1f} ms; "
          f"the slowest: {slow[0]} ({slow[1]})", flush=True)
    if rss:
        rss.append((round(time.monotonic() - t_start, 1), rss_kib(a.pid)))
        print("node RSS at each round's start (s, KiB):", rss, flush=True)
        print("node RSS every 10 s (s, KiB):", samples, flush=True)
        first, warm, last = rss[0][1], rss[min(1, len(rss) - 1)][1], rss[-1][1]
        print(f"node RSS: {first / 1024:.1f} MiB at the start, {warm / 1024:.1f} MiB after the first round, "
              f"{last / 1024:.1f} MiB at the end: {100 * (last - warm) / warm:+.1f} % after the first round", flush=True)
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"rounds": rounds, "codes": by, "rss_kib": rss, "rss_every_10_s": samples, "spawn_s": spawns}, f)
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
    spawn_at = dict(type=lambda t: [float(x) for x in t.split(",")], default=[0.03, 0.05, 0.25],
                    help="where spawns go, X,Y,Z (above the water: nothing makes way)")
    st.add_argument("--spawn-at", **spawn_at)
    st.add_argument("--cube", type=float, default=0.03, help="the spawned cubes' size, m")
    clean = dict(action="store_true", help="clients end with rclpy.shutdown, not as if killed")
    st.add_argument("--clean", **clean)
    st.add_argument("--no-churn", action="store_true", help="no subscriber joining and leaving the cloud")
    c = sub.add_parser("churn")
    c.add_argument("fluid", type=int)
    c.add_argument("stop", help="stops when this file exists")
    c.add_argument("--clean", **clean)
    sc = sub.add_parser("storm-client")
    sc.add_argument("k", type=int)
    sc.add_argument("calls", type=int)
    sc.add_argument("out")
    sc.add_argument("--spawn-at", **spawn_at)
    sc.add_argument("--cube", type=float, default=0.03)
    sc.add_argument("--clean", **clean)
    sl = sub.add_parser("stall")
    sl.add_argument("seconds", type=float)
    sl.add_argument("out")
    sub.add_parser("stalled-subscriber")
    a = p.parse_args()
    {"watch": watch, "storm": storm, "churn": churn, "storm-client": storm_client, "stall": stall,
     "stalled-subscriber": stalled_subscriber}[a.mode.replace("_", "-")](a)


if __name__ == "__main__":
    main()
