"""A real rclpy client against a running `fluidrig run config/scenes/ros_test_tank.yaml`.

Run by tests/ros/node_test.sh inside a private network namespace. Every check raises
with what it expected and what it saw; the script exits non-zero on the first failure.

    python node_client.py full  N_FLUID DT     # topics, services, parameters
    python node_client.py names NAMESPACE NODE # remapped names only
"""

import math
import sys
import time
import threading

import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, DurabilityPolicy, ReliabilityPolicy, HistoryPolicy
from rclpy.parameter import Parameter
from rclpy.executors import MultiThreadedExecutor

from sensor_msgs.msg import PointCloud2
from geometry_msgs.msg import PoseArray
from tf2_msgs.msg import TFMessage
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, String
from visualization_msgs.msg import Marker, MarkerArray
from std_srvs.srv import Empty, SetBool
from rcl_interfaces.srv import (
    DescribeParameters, GetParameters, ListParameters, SetParameters, SetParametersAtomically,
)
from simulation_interfaces.msg import Result, SimulationState, SimulatorFeatures
from simulation_interfaces.srv import (
    DeleteEntity, GetEntities, GetEntityState, GetSimulationState, GetSimulatorFeatures,
    ResetSimulation, SetEntityState, SetSimulationState, SpawnEntity, StepSimulation,
)

FLOATER_URDF = """<?xml version="1.0"?>
<robot name="floater">
  <link name="base">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.05 0.05 0.05"/></geometry></collision>
  </link>
</robot>
"""


def check(cond, what):
    if not cond:
        raise AssertionError(what)
    print("ok:", what.split("\n")[0][:110], flush=True)


def stamp(h):
    return h.stamp.sec + 1e-9 * h.stamp.nanosec


class Client(Node):
    def __init__(self, ns="", node="fluidrig"):
        super().__init__("fluidrig_test_client")
        self.lock = threading.Lock()
        self.clouds, self.poses, self.tf, self.tf_static, self.clock = [], [], [], [], []
        base = ns.rstrip("/")
        self.prefix = f"{base}/{node}"
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
        self.create_subscription(PointCloud2, f"{base}/fluid/particles", lambda m: self.add(self.clouds, m), reliable)
        self.create_subscription(PoseArray, f"{base}/rigid/poses", lambda m: self.add(self.poses, m), reliable)
        self.create_subscription(TFMessage, "/tf", lambda m: self.add(self.tf, m), reliable)
        self.create_subscription(TFMessage, "/tf_static", lambda m: self.add(self.tf_static, m), latched)
        self.create_subscription(Clock, "/clock", lambda m: self.add(self.clock, m), reliable)
        self.markers, self.rtf = [], []
        self.create_subscription(Float64, f"{base}/real_time_factor", lambda m: self.add(self.rtf, m), reliable)
        self.create_subscription(MarkerArray, f"{base}/markers", lambda m: self.add(self.markers, m), reliable)
        self.cli = {}
        for name, t in [("get_simulator_features", GetSimulatorFeatures), ("spawn_entity", SpawnEntity),
                        ("delete_entity", DeleteEntity), ("get_entities", GetEntities),
                        ("get_entity_state", GetEntityState), ("set_entity_state", SetEntityState),
                        ("reset_simulation", ResetSimulation), ("step_simulation", StepSimulation),
                        ("get_simulation_state", GetSimulationState), ("set_simulation_state", SetSimulationState),
                        ("reset", Empty), ("pause", SetBool), ("list_parameters", ListParameters),
                        ("get_parameters", GetParameters), ("set_parameters", SetParameters),
                        ("set_parameters_atomically", SetParametersAtomically),
                        ("describe_parameters", DescribeParameters)]:
            self.cli[name] = self.create_client(t, f"{self.prefix}/{name}")

    def late_latched(self, msg_type, topic, timeout=30.0):
        """Subscribes now (transient local, as rviz2's RobotModel does) and returns the
        first message."""
        got = []
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
        # Kept, not destroyed: destroying it while the executor's threads wait on it
        # crashes rclpy's executor ("destruction was requested").
        self.late_subs = getattr(self, "late_subs", []) + [self.create_subscription(msg_type, topic, lambda m: self.add(got, m), qos)]
        return self.wait_for(f"a late subscriber's first message on {topic}", lambda: got[0][1] if got else None, timeout)

    def tf2_latest(self, child):
        """What a tf2 buffer holds as the latest transform to `child`: the largest stamp,
        and of repeated stamps the first (tf2 drops the rest as TF_REPEATED_DATA)."""
        best = None
        with self.lock:
            for _, m in self.tf:
                for t in m.transforms:
                    if t.child_frame_id == child and (best is None or stamp(t.header) > stamp(best.header)):
                        best = t
        return best

    def timer_fired(self):
        with self.timer.lock:
            return list(self.timer.fired)

    def add(self, lst, m):
        with self.lock:
            lst.append((time.monotonic(), m))

    def call(self, name, req, timeout=30.0, tries=1):
        """The answer to `req`; a query (`tries` > 1) is asked again after timeout / tries
        without an answer: a request sent while the server's reply writer has not yet
        matched this client's reader is lost (DDS discovery; seen once in about 15
        runs as the first call of a fresh client)."""
        for _ in range(tries):
            fut = self.cli[name].call_async(req)
            end = time.monotonic() + timeout / tries
            while not fut.done() and time.monotonic() <= end:
                time.sleep(0.01)
            if fut.done():
                return fut.result()
        raise AssertionError(f"{name}: no answer in {timeout} s ({tries} tries)")

    def wait_for(self, what, pred, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self.lock:
                r = pred()
            if r:
                return r
            time.sleep(0.02)
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class SimTimer(Node):
    """A node on simulated time (use_sim_time) with a 50 Hz timer: the simulated times
    it fired at."""

    def __init__(self):
        super().__init__("fluidrig_sim_timer", parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.lock = threading.Lock()
        self.fired = []
        self.create_timer(0.02, self.fire)

    def fire(self):
        with self.lock:
            self.fired.append(self.get_clock().now().nanoseconds * 1e-9)


def xyz(cloud):
    names = [f.name for f in cloud.fields]
    a = np.frombuffer(bytes(cloud.data), dtype=np.float32).reshape(cloud.width, len(names))
    return names, a


def state_name(code):
    return {0: "stopped", 1: "playing", 2: "paused", 3: "quitting"}.get(code, str(code))


def main_full(c, n_fluid, dt):
    # --- services become available
    for name, cl in c.cli.items():
        check(cl.wait_for_service(timeout_sec=30.0), f"service {c.prefix}/{name} is served")

    # --- graph: names and types
    def topic_types():
        return dict(c.get_topic_names_and_types())
    types = c.wait_for("the node's topics in the graph",
                       lambda: (lambda t: t if all(k in t for k in ["/fluid/particles", "/rigid/poses", "/tf", "/tf_static", "/clock"]) else None)(topic_types()))
    check(types["/fluid/particles"] == ["sensor_msgs/msg/PointCloud2"], f"/fluid/particles type {types['/fluid/particles']}")
    check(types["/rigid/poses"] == ["geometry_msgs/msg/PoseArray"], f"/rigid/poses type {types['/rigid/poses']}")
    check(types["/tf"] == ["tf2_msgs/msg/TFMessage"], f"/tf type {types['/tf']}")
    check(types["/tf_static"] == ["tf2_msgs/msg/TFMessage"], f"/tf_static type {types['/tf_static']}")
    # One type (issue 21): the node runs no ros2-client spinner, whose /clock reader is
    # builtin_interfaces/msg/Time.
    check(types["/clock"] == ["rosgraph_msgs/msg/Clock"], f"/clock has the one type rosgraph_msgs/msg/Clock: {types['/clock']}")
    pubs = c.get_publishers_info_by_topic("/clock")
    check(all(p.topic_type == "rosgraph_msgs/msg/Clock" for p in pubs) and len(pubs) == 1,
          f"/clock has one publisher, of rosgraph_msgs/msg/Clock: {[p.topic_type for p in pubs]}")
    srv = dict(c.get_service_names_and_types())
    check(srv.get(f"{c.prefix}/spawn_entity") == ["simulation_interfaces/srv/SpawnEntity"],
          f"spawn_entity type {srv.get(c.prefix + '/spawn_entity')}")
    check(srv.get(f"{c.prefix}/pause") == ["std_srvs/srv/SetBool"], "pause is std_srvs/SetBool")

    # --- the node starts paused (start_paused:=true); play, then the cloud: count,
    # fields, the fluid falls under gravity
    r = c.call("get_simulation_state", GetSimulationState.Request(), tries=3)
    check(r.state.state == SimulationState.STATE_PAUSED, f"start_paused:=true starts paused: {state_name(r.state.state)}")
    r = c.call("set_simulation_state", SetSimulationState.Request(state=SimulationState(state=SimulationState.STATE_PLAYING)))
    check(r.result.result == Result.RESULT_OK, f"play: {r.result.error_message}")
    first = c.wait_for("a first cloud", lambda: c.clouds[0][1] if c.clouds else None)
    names, a = xyz(first)
    check(names == ["x", "y", "z", "speed"], f"cloud fields {names}")
    check(first.width == n_fluid and first.height == 1, f"cloud has the scene's {n_fluid} particles: {first.width}")
    check(first.header.frame_id == "world", f"cloud frame {first.header.frame_id}")
    t0 = stamp(first.header)
    check(t0 < 0.1, f"the first cloud comes early in the fall: t = {t0:.3f} s")
    z0 = float(a[:, 2].mean())
    # Free fall: before the lowest layer reaches the floor (0.1 m below it, at 0.14 s) the
    # block's mean height falls by g t^2 / 2 (internal pressure forces cancel); wall
    # friction on its sides slows it a little, hence 15 %.
    later = c.wait_for("a cloud 0.06-0.12 s after the first",
                       lambda: next((m for _, m in c.clouds if 0.06 <= stamp(m.header) - t0 <= 0.12), None))
    t1 = stamp(later.header)
    z1 = float(xyz(later)[1][:, 2].mean())
    v0 = float(a[:, 3].mean())
    drop_expected = v0 * (t1 - t0) + 0.5 * 9.81 * (t1 - t0) ** 2
    check(abs((z0 - z1) - drop_expected) <= 0.15 * drop_expected,
          f"the fluid falls: mean z {z0:.4f} -> {z1:.4f} m in {t1 - t0:.3f} s (free fall {drop_expected:.4f} m)")

    # --- clock monotonic, cloud stamps among clock stamps
    c.wait_for("clock messages", lambda: len(c.clock) > 5)
    with c.timer.lock:
        c.timer.fired.clear()
    with c.lock:
        clocks = [m.clock.sec + 1e-9 * m.clock.nanosec for _, m in c.clock]
        cloud_stamps = [stamp(m.header) for _, m in c.clouds]
    check(all(b >= a_ for a_, b in zip(clocks, clocks[1:])), f"/clock is monotonic over {len(clocks)} messages")
    clock_set = set(round(x, 9) for x in clocks)
    matched = sum(round(s, 9) in clock_set for s in cloud_stamps)
    check(matched >= len(cloud_stamps) - 2, f"cloud stamps are /clock times ({matched} of {len(cloud_stamps)})")
    # A 50 Hz timer on simulated time (use_sim_time): it reads the time from /clock and
    # fires once per 0.02 s of it. rclpy takes /clock best effort with a history of 1
    # (rclpy/time_source.py), so when its executor falls behind (a busy machine) the
    # clock it reads jumps by several ticks and the timer skips the periods jumped over
    # (rcl moves its next call past the time read): measured 30.6 to 50 firings a
    # simulated second from run to run. So: every firing is at a simulated time (within
    # 0.5 s of the /clock values this client received, whose own reader may lag the
    # timer's; not the wall clock's); never more than one per period (+3: a firing is
    # stamped when its callback runs, a tick or two into its period, so the window's
    # first may be late); and at least 40 % of the periods. A timer on the wall clock,
    # or one that never sees /clock advance, fails one of the three.
    window = c.wait_for("1 simulated second of sim-time timer firings",
                        lambda: (lambda f: f if len(f) > 2 and f[-1] - f[0] >= 1.0 else None)(c.timer_fired()), timeout=90.0)
    with c.lock:
        seen = [m.clock.sec + 1e-9 * m.clock.nanosec for _, m in c.clock]
    span = window[-1] - window[0]
    periods = span / 0.02
    check(min(seen) - 0.5 <= window[0] and window[-1] <= max(seen) + 0.5,
          f"the sim-time timer fires at simulated times ({window[0]:.3f}..{window[-1]:.3f} s; "
          f"/clock read {min(seen):.3f}..{max(seen):.3f} s)")
    check(0.4 * periods <= len(window) - 1 <= periods + 3,
          f"a 50 Hz sim-time timer fires {(len(window) - 1) / span:.1f} times a simulated second "
          f"({len(window)} firings over {span:.3f} s: at most one per period, at least 40 % of them)")

    # --- real_time_factor: every wall second of play, simulated over wall seconds; the
    # same ratio as /clock's progress against its arrival times over those seconds
    # (a factor 2 allows for the windows' different ends)
    rtf = c.wait_for("two real_time_factor messages", lambda: list(c.rtf) if len(c.rtf) >= 2 else None)
    (w0, _), (w1, last) = rtf[0], rtf[-1]
    with c.lock:
        span = [(tm, m.clock.sec + 1e-9 * m.clock.nanosec) for tm, m in c.clock if w0 <= tm <= w1]
    by_clock = (span[-1][1] - span[0][1]) / (span[-1][0] - span[0][0])
    mean_rtf = sum(m.data for _, m in rtf[1:]) / (len(rtf) - 1)
    check(all(math.isfinite(m.data) and m.data > 0 for _, m in rtf) and 0.5 <= mean_rtf / by_clock <= 2.0,
          f"real_time_factor {mean_rtf:.3f} over {len(rtf)} messages; /clock's progress says {by_clock:.3f}")

    # --- poses and TF
    pa = c.wait_for("poses", lambda: c.poses[-1][1] if c.poses else None)
    check(len(pa.poses) == 2 and pa.header.frame_id == "world", f"rigid/poses has box and pillar: {len(pa.poses)}")
    tf_children = c.wait_for("tf for box", lambda: {t.child_frame_id for _, m in c.tf for t in m.transforms} or None)
    check("box" in tf_children, f"/tf has the box: {tf_children}")
    st = c.wait_for("tf_static", lambda: c.tf_static[-1][1] if c.tf_static else None)
    check([t.child_frame_id for t in st.transforms] == ["pillar"], f"/tf_static has the pillar")
    check(abs(st.transforms[0].transform.translation.x - 0.27) < 1e-6, "the pillar's static transform is where the scene puts it")

    # --- markers (issue 21): DELETEALL, the tank's edges, one marker per body shape at the body's pose
    ma = c.wait_for("a marker array", lambda: c.markers[-1][1] if c.markers else None)
    kinds = [(m.ns, m.type, m.action) for m in ma.markers]
    check(kinds[0][2] == Marker.DELETEALL, f"the array starts with DELETEALL: {kinds[:1]}")
    tank = [m for m in ma.markers if m.ns == "tank"]
    check(len(tank) == 1 and tank[0].type == Marker.LINE_LIST and len(tank[0].points) == 24, "the tank: its 12 edges")
    by_ns = {m.ns: m for m in ma.markers[1:] if m.ns != "tank"}
    check(set(by_ns) == {"box", "pillar"} and by_ns["box"].type == Marker.CUBE and by_ns["pillar"].type == Marker.CYLINDER,
          f"one marker per body shape: {sorted((k, v.type) for k, v in by_ns.items())}")
    box_m = by_ns["box"]
    check(abs(box_m.scale.x - 0.06) < 1e-9 and abs(by_ns["pillar"].scale.z - 0.2) < 1e-9, "markers sized as the shapes")
    same_time = c.wait_for("/tf of the marker array's time", lambda: next((t for _, m in c.tf for t in m.transforms
                                                                          if t.child_frame_id == "box"
                                                                          and stamp(t.header) == stamp(box_m.header)), None))
    tp, mp = same_time.transform.translation, box_m.pose.position
    check(max(abs(tp.x - mp.x), abs(tp.y - mp.y), abs(tp.z - mp.z)) < 1e-9, f"the box's marker is at the box's pose: {mp.x:.4f} {mp.y:.4f} {mp.z:.4f}")

    # --- features and entities
    f = c.call("get_simulator_features", GetSimulatorFeatures.Request()).features
    for feat in [SimulatorFeatures.SPAWNING, SimulatorFeatures.DELETING, SimulatorFeatures.STEP_SIMULATION_MULTIPLE,
                 SimulatorFeatures.SIMULATION_RESET, SimulatorFeatures.ENTITY_STATE_SETTING]:
        check(feat in f.features, f"feature {feat} offered")
    check(list(f.spawn_formats) == ["urdf"], "spawn format urdf")
    r = c.call("get_entities", GetEntities.Request())
    check(r.result.result == Result.RESULT_OK and list(r.entities) == ["box", "pillar"], f"entities {list(r.entities)}")
    req = GetEntities.Request()
    req.filters.filter = "^b"
    r = c.call("get_entities", req)
    check(list(r.entities) == ["box"], f"regex filter ^b: {list(r.entities)}")

    # --- spawn a URDF string; it appears in poses and moves
    req = SpawnEntity.Request()
    req.name = "floater"
    req.resource_string = FLOATER_URDF
    req.initial_pose.pose.position.x, req.initial_pose.pose.position.y, req.initial_pose.pose.position.z = 0.07, 0.1, 0.33
    r = c.call("spawn_entity", req)
    check(r.result.result == Result.RESULT_OK and r.entity_name == "floater", f"spawn floater: {r.result.error_message}")
    t_spawn = time.monotonic()
    p3 = c.wait_for("poses with the floater", lambda: [m for tm, m in c.poses if tm > t_spawn and len(m.poses) == 3] or None)
    z_a = p3[0].poses[2].position.z
    p3b = c.wait_for("the floater falling", lambda: next((m for tm, m in c.poses if tm > t_spawn and len(m.poses) == 3
                                                             and m.poses[2].position.z < z_a - 0.01), None))
    check(p3b.poses[2].position.z < z_a - 0.01, f"the floater moves: z {z_a:.3f} -> {p3b.poses[2].position.z:.3f}")
    r = c.call("get_entities", GetEntities.Request())
    check(list(r.entities) == ["box", "pillar", "floater"], f"entities after spawn {list(r.entities)}")
    # Issue 21: a URDF entity's links are ENTITY/LINK frames, the root on the world;
    # its URDF is latched on ENTITY/robot_description.
    parent = c.wait_for("a transform to floater/base", lambda: next((t.header.frame_id for tm, m in c.tf if tm > t_spawn
                                                                    for t in m.transforms if t.child_frame_id == "floater/base"), None))
    check(parent == "world", f"floater/base hangs off world: {parent}")
    desc = c.late_latched(String, "/floater/robot_description")
    check(desc.data == FLOATER_URDF, f"a late subscriber gets floater's URDF ({len(desc.data)} characters)")
    r = c.call("spawn_entity", req)
    check(r.result.result == SpawnEntity.Response.NAME_NOT_UNIQUE, f"same name again: NAME_NOT_UNIQUE ({r.result.error_message})")
    req.allow_renaming = True
    req.initial_pose.pose.position.x = 0.2
    r = c.call("spawn_entity", req)
    check(r.result.result == Result.RESULT_OK and r.entity_name == "floater_1", f"renamed spawn: {r.entity_name}")

    bad = SpawnEntity.Request()
    bad.name = "broken"
    bad.resource_string = "<robot name='x'><link name='a'><collision><geometry><box size='1 2'/></geometry></collision></link>"
    r = c.call("spawn_entity", bad)
    check(r.result.result == SpawnEntity.Response.RESOURCE_PARSE_ERROR and r.result.error_message,
          f"broken URDF: RESOURCE_PARSE_ERROR: {r.result.error_message}")
    bad.resource_string = FLOATER_URDF
    bad.initial_pose.pose.position.z = 5.0
    r = c.call("spawn_entity", bad)
    check(r.result.result == SpawnEntity.Response.INVALID_POSE, f"outside the tank: INVALID_POSE: {r.result.error_message}")
    bad.initial_pose.pose.position.z = 0.3
    bad.resource_string, bad.uri = "", ""
    r = c.call("spawn_entity", bad)
    check(r.result.result == SpawnEntity.Response.NO_RESOURCE, f"no resource: NO_RESOURCE: {r.result.error_message}")
    # Issue 22: a NaN collision origin once deleted the whole fluid, a 1e7 m box aborted the
    # node. Both are refused, and the fluid the node holds stays.
    t_before = time.monotonic()
    width = c.wait_for("a cloud before the bad spawns", lambda: next((m.width for tm, m in reversed(c.clouds)
                                                                      if tm > t_before), None))
    bad.resource_string = FLOATER_URDF.replace("<collision>", '<collision><origin xyz="nan 0 0"/>')
    r = c.call("spawn_entity", bad)
    check(r.result.result == SpawnEntity.Response.RESOURCE_PARSE_ERROR and "origin must be finite" in r.result.error_message,
          f"NaN origin: RESOURCE_PARSE_ERROR: {r.result.error_message}")
    bad.resource_string = FLOATER_URDF.replace('size="0.05 0.05 0.05"', 'size="1e7 1e7 1e7"')
    r = c.call("spawn_entity", bad)
    check(r.result.result == Result.RESULT_OPERATION_FAILED and "memory budget" in r.result.error_message,
          f"1e7 m box: OPERATION_FAILED over the memory budget: {r.result.error_message}")
    t_after = time.monotonic()
    after = c.wait_for("a cloud after the bad spawns", lambda: next((m.width for tm, m in reversed(c.clouds)
                                                                     if tm > t_after), None))
    check(after == width, f"the fluid is kept: {width} particles before the bad spawns, {after} after")
    r = c.call("get_simulation_state", GetSimulationState.Request())
    check(r.state.state == SimulationState.STATE_PLAYING, "the node is still up and playing after bad requests")

    r = c.call("delete_entity", DeleteEntity.Request(entity="nope"))
    check(r.result.result == Result.RESULT_NOT_FOUND and "nope" in r.result.error_message,
          f"delete unknown: NOT_FOUND: {r.result.error_message}")
    r = c.call("delete_entity", DeleteEntity.Request(entity="floater_1"))
    check(r.result.result == Result.RESULT_OK, "delete floater_1")
    r = c.call("get_entities", GetEntities.Request())
    check(list(r.entities) == ["box", "pillar", "floater"], f"entities after delete {list(r.entities)}")

    # --- step while playing, pause, step N
    r = c.call("step_simulation", StepSimulation.Request(steps=5))
    check(r.result.result == Result.RESULT_INCORRECT_STATE, f"step while playing: INCORRECT_STATE: {r.result.error_message}")
    r = c.call("set_simulation_state", SetSimulationState.Request(state=SimulationState(state=SimulationState.STATE_PAUSED)))
    check(r.result.result == Result.RESULT_OK, "pause")
    r = c.call("set_simulation_state", SetSimulationState.Request(state=SimulationState(state=SimulationState.STATE_PAUSED)))
    check(r.result.result == SetSimulationState.Response.ALREADY_IN_TARGET_STATE, "pause again: ALREADY_IN_TARGET_STATE")
    r = c.call("get_simulation_state", GetSimulationState.Request())
    check(r.state.state == SimulationState.STATE_PAUSED, f"state {state_name(r.state.state)}")
    time.sleep(0.5)
    with c.lock:
        t_before = c.clock[-1][1].clock
        n_clock = len(c.clock)
    t_before = t_before.sec + 1e-9 * t_before.nanosec
    time.sleep(0.5)
    with c.lock:
        check(len(c.clock) == n_clock, "no clock ticks while paused")
        n_rtf = len(c.rtf)
    time.sleep(1.2)
    with c.lock:
        check(len(c.rtf) == n_rtf, "no real_time_factor while paused")
    t_call = time.monotonic()
    r = c.call("step_simulation", StepSimulation.Request(steps=25))
    check(r.result.result == Result.RESULT_OK, f"step 25: {r.result.error_message}")
    # The clock may tick mid-request (at 100 Hz of sim time) and its last tick may
    # arrive after the reply (another topic): wait until it has been quiet a while.
    after = c.wait_for("the clock to settle after stepping",
                       lambda: c.clock[-1][1] if c.clock and c.clock[-1][0] > t_call
                       and time.monotonic() - c.clock[-1][0] > 0.3 else None)
    t_after = after.clock.sec + 1e-9 * after.clock.nanosec
    # Constant steps of dt: 25 steps are 25 dt, to the clock's nanosecond rounding.
    check(abs((t_after - t_before) - 25 * dt) < 2e-9 * 25 + 1e-9,
          f"25 steps advance the clock by 25 dt = {25 * dt:.6f} s: {t_after - t_before:.9f}")

    # --- entity state get and set
    r = c.call("get_entity_state", GetEntityState.Request(entity="box"))
    check(r.result.result == Result.RESULT_OK and r.state.header.frame_id == "world", "get_entity_state box")
    s = SetEntityState.Request(entity="box")
    s.state.pose.position.x, s.state.pose.position.y, s.state.pose.position.z = 0.2, 0.08, 0.3
    s.state.pose.orientation.w = 1.0
    s.state.twist.linear.z = -0.5
    t_set = time.monotonic()
    r = c.call("set_entity_state", s)
    check(r.result.result == Result.RESULT_OK, f"set_entity_state box: {r.result.error_message}")
    r = c.call("get_entity_state", GetEntityState.Request(entity="box"))
    p = r.state.pose.position
    check(abs(p.x - 0.2) < 1e-5 and abs(p.y - 0.08) < 1e-5 and abs(p.z - 0.3) < 1e-5 and abs(r.state.twist.linear.z + 0.5) < 1e-5,
          f"the box is where it was put: {p.x:.5f} {p.y:.5f} {p.z:.5f}, vz {r.state.twist.linear.z:.4f}")
    # While paused the clock stands still, yet a tf2 listener's latest transform must be
    # the new pose: the frame is stamped a nanosecond after the last.
    c.wait_for("/tf after the box was placed", lambda: any(tm > t_set and any(t.child_frame_id == "box" for t in m.transforms)
                                                           for tm, m in c.tf))
    latest = c.tf2_latest("box").transform.translation
    check(abs(latest.x - 0.2) < 1e-5 and abs(latest.y - 0.08) < 1e-5 and abs(latest.z - 0.3) < 1e-5,
          f"a tf2 listener's latest box transform is the new pose: {latest.x:.5f} {latest.y:.5f} {latest.z:.5f}")
    s.entity = "ghost"
    r = c.call("set_entity_state", s)
    check(r.result.result == Result.RESULT_NOT_FOUND, "set_entity_state ghost: NOT_FOUND")

    # --- twenty concurrent calls, each answered for what it asked
    futs = []
    for k in range(20):
        if k % 3 == 0:
            futs.append(("state", k, c.cli["get_entity_state"].call_async(GetEntityState.Request(entity="box" if k % 2 == 0 else f"nope_{k}"))))
        elif k % 3 == 1:
            futs.append(("delete", k, c.cli["delete_entity"].call_async(DeleteEntity.Request(entity=f"missing_{k}"))))
        else:
            futs.append(("entities", k, c.cli["get_entities"].call_async(GetEntities.Request())))
    end = time.monotonic() + 30
    while not all(f.done() for _, _, f in futs) and time.monotonic() < end:
        time.sleep(0.01)
    good = 0
    for kind, k, f in futs:
        if not f.done():
            continue
        r = f.result()
        if kind == "state":
            good += (r.result.result == Result.RESULT_OK) if k % 2 == 0 else (r.result.result == Result.RESULT_NOT_FOUND and f"nope_{k}" in r.result.error_message)
        elif kind == "delete":
            good += r.result.result == Result.RESULT_NOT_FOUND and f"missing_{k}" in r.result.error_message
        else:
            good += list(r.entities) == ["box", "pillar", "floater"]
    check(good == 20, f"twenty concurrent calls answered correctly: {good}/20")

    # --- reset: time, state and spawned entities back; the fluid as at the start
    t_call = time.monotonic()
    r = c.call("reset_simulation", ResetSimulation.Request(scope=ResetSimulation.Request.SCOPE_DEFAULT))
    check(r.result.result == Result.RESULT_OK, f"reset: {r.result.error_message}")
    cloud_a = c.wait_for("the cloud after reset", lambda: next((m for tm, m in c.clouds if tm > t_call), None))
    check(stamp(cloud_a.header) == 0.0, f"after reset the cloud is stamped 0: {stamp(cloud_a.header)}")
    clk = c.wait_for("the clock after reset", lambda: next((m for tm, m in c.clock if tm > t_call), None))
    check(clk.clock.sec == 0 and clk.clock.nanosec == 0, "after reset /clock reads 0")
    r = c.call("get_entities", GetEntities.Request())
    check(list(r.entities) == ["box", "pillar"], f"reset removed the spawned entity: {list(r.entities)}")
    a_pts = xyz(cloud_a)[1]
    check(a_pts.shape[0] == n_fluid and a_pts[:, 2].min() > 0.1 - 1e-6 and a_pts[:, 3].max() == 0.0,
          f"the fluid is the initial block again (z from {a_pts[:, 2].min():.4f}, at rest)")
    r = c.call("get_simulation_state", GetSimulationState.Request())
    check(r.state.state == SimulationState.STATE_PAUSED, "a reset keeps the pause")
    c.call("step_simulation", StepSimulation.Request(steps=50))
    t_call = time.monotonic()
    c.call("reset", Empty.Request())
    # (the 50 steps' last cloud may arrive after the steps' reply: the reset's is stamped 0)
    cloud_b = c.wait_for("the cloud after the second reset",
                         lambda: next((m for tm, m in c.clouds if tm > t_call and stamp(m.header) == 0.0), None))
    check(bytes(cloud_b.data) == bytes(cloud_a.data), "two resets give the same fluid, bit for bit")

    # --- std_srvs pause
    r = c.call("pause", SetBool.Request(data=False))
    check(r.success, f"pause(false) plays: {r.message}")
    r = c.call("get_simulation_state", GetSimulationState.Request())
    check(r.state.state == SimulationState.STATE_PLAYING, "playing again")

    # --- parameters
    names = c.call("list_parameters", ListParameters.Request()).result.names
    for n in ["scene", "publish_rate", "clock_rate", "point_fields", "reliability", "max_points", "oversize", "real_time_factor",
              "start_paused", "world_frame", "max_memory_gib", "spawn_roots"]:
        check(n in names, f"parameter {n} listed")
    vals = c.call("get_parameters", GetParameters.Request(names=["publish_rate", "point_fields", "reliability"])).values
    check(vals[0].double_value == 30.0, f"publish_rate reads 30: {vals[0].double_value}")
    check(list(vals[1].string_array_value) == ["speed"], f"point_fields reads speed: {list(vals[1].string_array_value)}")
    check(vals[2].string_value == "reliable", "reliability reads reliable")
    res = c.call("set_parameters", SetParameters.Request(parameters=[Parameter("publish_rate", value=5.0).to_parameter_msg()])).results
    check(res[0].successful, f"set publish_rate 5: {res[0].reason}")
    res = c.call("set_parameters", SetParameters.Request(parameters=[Parameter("publish_rate", value=-1.0).to_parameter_msg()])).results
    check(not res[0].successful and "publish_rate" in res[0].reason, f"publish_rate -1 refused: {res[0].reason}")
    res = c.call("set_parameters", SetParameters.Request(parameters=[Parameter("reliability", value="best_effort").to_parameter_msg()])).results
    check(not res[0].successful and "read-only" in res[0].reason, f"reliability is read-only: {res[0].reason}")
    # Issue 22: any participant can set parameters; none may widen what spawns can read.
    res = c.call("set_parameters", SetParameters.Request(parameters=[Parameter("spawn_roots", value=["/"]).to_parameter_msg()])).results
    check(not res[0].successful and "read-only" in res[0].reason, f"spawn_roots is read-only: {res[0].reason}")
    reasons = []
    for path in ["/etc/passwd", "/etc/no_such_scene.yaml"]:
        res = c.call("set_parameters", SetParameters.Request(parameters=[Parameter("scene", value=path).to_parameter_msg()])).results
        reasons.append(res[0].reason.replace(path, "PATH"))
        check(not res[0].successful and "refused" in res[0].reason, f"scene {path} refused: {res[0].reason}")
    check(reasons[0] == reasons[1], "a scene outside the roots is refused alike whether or not it exists")
    # The node serves the parameter services itself (no ros2-client spinner): all or none.
    res = c.call("set_parameters_atomically", SetParametersAtomically.Request(parameters=[
        Parameter("clock_rate", value=200.0).to_parameter_msg(), Parameter("max_points", value=-3).to_parameter_msg()])).result
    check(not res.successful and "max_points" in res.reason, f"atomically with one bad value refused: {res.reason}")
    vals = c.call("get_parameters", GetParameters.Request(names=["clock_rate"])).values
    check(vals[0].double_value == 100.0, f"... and clock_rate kept 100: {vals[0].double_value}")
    res = c.call("set_parameters_atomically", SetParametersAtomically.Request(parameters=[
        Parameter("clock_rate", value=200.0).to_parameter_msg(), Parameter("max_points", value=50000).to_parameter_msg()])).result
    check(res.successful, f"atomically with good values: {res.reason}")
    vals = c.call("get_parameters", GetParameters.Request(names=["clock_rate", "max_points"])).values
    check(vals[0].double_value == 200.0 and vals[1].integer_value == 50000, "both set")
    d = c.call("describe_parameters", DescribeParameters.Request(names=["publish_rate", "nope"])).descriptors
    check(d[0].name == "publish_rate" and d[0].type == 3 and d[1].type == 0,
          f"describe: publish_rate a double, nope not set: {d[0].type} {d[1].type}")
    res = c.call("set_parameters", SetParameters.Request(parameters=[Parameter("point_fields", value=["pressure", "density"]).to_parameter_msg()])).results
    check(res[0].successful, "set point_fields pressure, density")
    t_set = time.monotonic()
    got = c.wait_for("three clouds at the new rate", lambda: (lambda l: l if len(l) >= 3 else None)(
        [m for tm, m in c.clouds if tm > t_set + 0.3]))
    gaps = [stamp(b.header) - stamp(a_.header) for a_, b in zip(got, got[1:])]
    check(all(abs(g - 0.2) < 0.2 * 0.05 + 2 * dt for g in gaps[:2]), f"publish_rate 5 takes effect: frames {gaps[:2]} s apart in sim time")
    check([f.name for f in got[-1].fields] == ["x", "y", "z", "pressure", "density"], "the new point fields arrive")
    dens = xyz(got[-1])[1][:, 4]
    check(800 < float(np.median(dens)) < 1200, f"density field reads water: median {float(np.median(dens)):.1f} kg/m^3")


def main_names(c):
    for name in ["spawn_entity", "get_simulation_state"]:
        check(c.cli[name].wait_for_service(timeout_sec=30.0), f"service {c.prefix}/{name} is served")
    r = c.call("get_simulation_state", GetSimulationState.Request(), tries=3)
    check(r.state.state == SimulationState.STATE_PAUSED, "start_paused:=true starts paused")
    base = c.prefix.rsplit("/", 1)[0]
    types = c.wait_for("remapped topics", lambda: (lambda t: t if f"{base}/water/cloud" in t else None)(dict(c.get_topic_names_and_types())))
    # The writer is discovered (DDS) before the node's graph message names its node:
    # wait for the name (rclpy says _CREATED_BY_BARE_DDS_APP_ until then).
    def named():
        p = c.get_publishers_info_by_topic(f"{base}/water/cloud")
        return p if p and all(i.node_name != "_CREATED_BY_BARE_DDS_APP_" for i in p) else None
    try:
        pubs = c.wait_for("the cloud's publisher to be named", named, timeout=10.0)
    except AssertionError:
        pubs = c.get_publishers_info_by_topic(f"{base}/water/cloud")
    check([(p.node_name, p.node_namespace, p.topic_type) for p in pubs] == [("water", base, "sensor_msgs/msg/PointCloud2")],
          f"the cloud is published by node {base}/water on the remapped name: {[(p.node_name, p.node_namespace) for p in pubs]}")
    check(c.get_publishers_info_by_topic(f"{base}/fluid/particles") == [], "nothing is published on the name remapped away")
    check(f"{base}/rigid/poses" in types, f"rigid/poses under the namespace {base}")


if __name__ == "__main__":
    mode = sys.argv[1]
    rclpy.init()
    if mode == "full":
        c = Client()
    else:
        c = Client(ns=sys.argv[2], node=sys.argv[3])
    ex = MultiThreadedExecutor(num_threads=2)
    ex.add_node(c)
    c.timer = SimTimer()
    ex.add_node(c.timer)
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    code = 1
    try:
        if mode == "full":
            main_full(c, int(sys.argv[2]), float(sys.argv[3]))
        else:
            main_names(c)
        print("ALL CHECKS PASSED", flush=True)
        code = 0
    except Exception:
        import traceback
        traceback.print_exc()
    sys.stdout.flush()
    sys.stderr.flush()
    # rclpy 9 can abort ("terminate called without an active exception") when the
    # interpreter exits while the executor's threads wind down; the verdict is already
    # printed, so leave without running the interpreter's teardown.
    import os
    os._exit(code)
