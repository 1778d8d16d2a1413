"""Every subscription of every node is sent random and malformed messages (wrong sizes and
encodings, NaN, inf, huge values, stamps going back, empty arrays): no node crashes, no command
leaves its limits, the rejections are counted in the node's /diagnostics, and the node still
answers a good message afterwards. Seeded: the same messages every run."""
import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, JointState, PointCloud2, PointField
from test_nodes import LATCHED, QOS, line_frame, publish_layout

from tactile_servo.core.robot import ARM_JOINT_NAMES, arm_urdf_path
from tactile_servo.ros.codecs import from_time, to_time
from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, wait_until

MESSAGES_PER_TOPIC = 400
# what the test reads is queued deep: it takes one callback per spin, the nodes answer faster
DEEP = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
NASTY = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 0.0, -1.0, 3.0e9]


pytestmark = pytest.mark.filterwarnings("ignore:overflow encountered in cast")


def nasty_float(rng) -> float:
    return float(rng.choice(NASTY)) if rng.random() < 0.6 else float(rng.normal(0, 10))


def nasty_stamp(rng):
    # stamps that go back, repeat, jump; sec is int32 and nanosec < 1e9 by the message itself
    return to_time(float(rng.choice([0.0, 1e-9, 5.0, 1e6, rng.uniform(0, 100)])))


def random_image(rng) -> Image:
    msg = Image()
    msg.header.stamp = nasty_stamp(rng)
    msg.encoding = str(rng.choice(["32FC1", "mono8", "rgb8", "", "16UC1", "32FC3"]))
    msg.height, msg.width = int(rng.choice([0, 1, 45, 46, 300])), int(rng.choice([0, 16, 15, 1]))
    msg.step = int(rng.choice([msg.width * 4, msg.width, 0, 7]))
    n = int(rng.choice([msg.height * msg.step, 0, 3, msg.height * msg.step + 1]))
    values = np.array([nasty_float(rng) for _ in range(min(n // 4 + 1, 64))], dtype=np.float32)
    data = np.resize(values, n // 4 + 1).tobytes()[:n]
    msg.data = data
    msg.is_bigendian = bool(rng.random() < 0.2)
    return msg


def random_odometry(rng) -> Odometry:
    msg = Odometry()
    msg.header.stamp = nasty_stamp(rng)
    msg.child_frame_id = str(rng.choice(["tactile_contact", "", "elsewhere"]))
    msg.pose.pose.position.x = nasty_float(rng)
    msg.pose.pose.position.y = nasty_float(rng)
    msg.twist.twist.linear.x = nasty_float(rng)
    msg.pose.covariance[0] = nasty_float(rng)
    msg.twist.covariance[0] = nasty_float(rng)
    return msg


def random_joint_state(rng, names) -> JointState:
    msg = JointState()
    msg.header.stamp = nasty_stamp(rng)
    k = int(rng.integers(0, len(names) + 3))
    pool = list(names) + ["nobody", ""]
    msg.name = [str(rng.choice(pool)) for _ in range(k)]
    msg.position = [nasty_float(rng) for _ in range(int(rng.choice([k, 0, k + 1, 1])))]
    msg.velocity = [nasty_float(rng) for _ in range(int(rng.integers(0, 3)))]
    return msg


def random_pose(rng) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = nasty_stamp(rng)
    msg.header.frame_id = str(rng.choice(["base_link", "", "world"]))
    p = msg.pose.position
    p.x, p.y, p.z = nasty_float(rng), nasty_float(rng), nasty_float(rng)
    return msg


def random_cloud(rng) -> PointCloud2:
    msg = PointCloud2()
    msg.header.stamp = nasty_stamp(rng)
    names = ["x", "y", "z", "row", "col", "sample_offset_s", "dead"]
    k = int(rng.integers(0, len(names) + 2))
    msg.fields = [PointField(name=str(rng.choice(names + ["w"])), offset=4 * i,
                             datatype=int(rng.choice([PointField.FLOAT32, PointField.UINT8])),
                             count=1) for i in range(k)]
    msg.height, msg.width = 1, int(rng.choice([0, 1, 706, 707]))
    msg.point_step = int(rng.choice([28, 4 * k, 0]))
    msg.row_step = msg.point_step * msg.width
    n = int(rng.choice([msg.row_step, 0, 5]))
    msg.data = np.resize(np.array([nasty_float(rng) for _ in range(8)], dtype=np.float32),
                         n // 4 + 1).tobytes()[:n]
    return msg


def random_impulse(rng) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp = nasty_stamp(rng)
    msg.header.frame_id = str(rng.choice(["forearm_skin", "world", "", "moon"]))
    v = msg.vector
    v.x, v.y, v.z = (nasty_float(rng) * 1e-3 if rng.random() < 0.3 else nasty_float(rng)
                     for _ in range(3))
    return msg


class DiagnosticsWatch:
    """The newest ``<node>: ...`` status values from /diagnostics."""

    def __init__(self, listener, name: str):
        self.listener, self.name, self.values, self.count = listener, name, {}, 0
        self.messages: list[str] = []
        self.stamp_s = 0.0  # of the newest status (the node's clock: wall time here)
        listener.node.create_subscription(DiagnosticArray, "/diagnostics", self._on, DEEP)

    def _on(self, msg):
        stamp = from_time(msg.header.stamp)
        for s in msg.status:
            if s.name == self.name:
                self.messages.append(s.message)
                self.count += 1
                if stamp >= self.stamp_s:  # the newest, whatever order they arrive in
                    self.values = {kv.key: kv.value for kv in s.values}
                    self.stamp_s = stamp

    def settle(self, after_s: float | None = None):
        """Call once the node answered the last message sent: a status stamped after
        ``after_s`` (default now: the nodes stamp their state with the wall clock; a simulator
        its loop status with sim time) counts every message before it (the node publishes one
        every second; statuses and answers travel on different topics, so one published
        earlier may still arrive)."""
        after_s = time.time() if after_s is None else after_s
        assert wait_until(lambda: self.listener.spin_once(0.01) or self.stamp_s > after_s, 30,
                          poll_s=0.0)

    def rejected(self) -> int:
        return int(self.values.get("rejected_messages", 0))


def fuzz(listener, topics: dict, watch: DiagnosticsWatch, seed: int):
    """Publish MESSAGES_PER_TOPIC random messages on each topic; wait until the node's
    diagnostics have counted rejections."""
    rng = np.random.default_rng(seed)
    # the latched layout is read with transient local durability: a volatile writer won't match
    pubs = {t: listener.node.create_publisher(kind, t, LATCHED if kind is PointCloud2 else QOS)
            for t, (kind, _) in topics.items()}
    for pub in pubs.values():  # both ways: the node reports the match on /diagnostics
        listener.wait_subscribed(watch.name, pub)
    for _ in range(MESSAGES_PER_TOPIC):
        for topic, (_, make) in topics.items():
            pubs[topic].publish(make(rng))
        listener.spin_once(0.002)  # paced: a burst would overrun the writers' depth-100 history
    assert wait_until(lambda: listener.spin_once(0.01) or watch.rejected() > 0, 20, poll_s=0.0)
    return pubs


def assert_alive(*procs):
    for p in procs:
        assert p.poll() is None, p.output()[-3000:]


def answer_after_fuzzing(listener, proc, watch, pub, good, answers):
    """The node is alive, answers a good message (stamped after every fuzzed one) and its
    diagnostics are settled. It answers in order: once the good message's answer is in, so are
    all the others."""
    assert_alive(proc)
    before = len(answers)
    good.header.stamp = to_time(2e9)
    pub.publish(good)
    assert wait_until(lambda: listener.spin_once(0.01) or any(
        m.header.stamp.sec == 2_000_000_000 for m in answers[before:]), 20, poll_s=0.0)
    watch.settle()
    assert_alive(proc)


@pytest.fixture
def limits():
    from tactile_servo.core.bottle.forearm_ik import ForearmIk, IkConfig

    ik = ForearmIk(arm_urdf_path(), IkConfig(), ARM_JOINT_NAMES, np.zeros(7))
    return ik.lower, ik.upper


def test_tactile_features_survives_fuzzing_and_still_answers(tmp_path):
    with SkinListener() as listener:
        out = []
        listener.node.create_subscription(Odometry, "tactile/features", out.append, DEEP)
        watch = DiagnosticsWatch(listener, "tactile_features: state")
        with NodeProcess("tactile_features", log_path=tmp_path / "f.log") as proc:
            layout_pub, _ = publish_layout(listener)  # kept: the latched message lives with it
            # the good layout is in before the fuzzing: every frame is then used or rejected
            assert wait_until(lambda: listener.spin_once(0.01) or
                              "layout received: waiting for frames" in watch.messages, 30,
                              poll_s=0.0)
            fuzz(listener, {"skin/frame": (Image, random_image),
                            "skin/layout": (PointCloud2, random_cloud)}, watch, seed=1)
            assert_alive(proc)
            # the good layout again (some fuzzed ones may have been valid)
            layout_pub, _ = publish_layout(listener)
            before = len(out)
            good = listener.node.create_publisher(Image, "skin/frame", QOS)
            for k in range(5):
                good.publish(line_frame(1e7 + k / 300))
            assert wait_until(lambda: listener.spin_once(0.01) or len(out) >= before + 5, 20,
                              poll_s=0.0)
            watch.settle()
            assert_alive(proc)
    keys = set(watch.values)
    frame_rejections = sum(int(v) for k, v in watch.values.items()
                           if k.startswith("rejected.skin/frame."))
    # each frame that arrived was either turned into features or rejected, none lost
    assert frame_rejections + len(out) == int(watch.values["received.skin/frame"]), watch.values
    assert frame_rejections > 100, watch.values
    assert {"rejected.skin/frame.encoding", "rejected.skin/frame.height",
            "rejected.skin/layout.fields"} <= keys, keys
    for m in out:
        assert all(math.isfinite(v) for v in (m.pose.pose.position.x,
                                              m.twist.twist.linear.x)), m


@pytest.mark.parametrize("node,limit", [("pid_controller", 0.25), ("ddmpc_controller", 0.25)])
def test_tilt_controllers_survive_fuzzing_within_their_limits(tmp_path, node, limit):
    with SkinListener() as listener:
        tilts = []
        listener.node.create_subscription(JointState, "controller/forearm_tilt", tilts.append,
                                          DEEP)
        watch = DiagnosticsWatch(listener, f"{node}: state")
        with NodeProcess(node, log_path=tmp_path / f"{node}.log") as proc:
            pubs = fuzz(listener, {"tactile/features": (Odometry, random_odometry)}, watch,
                        seed=2)
            good = Odometry()
            good.pose.pose.position.x = 0.13
            answer_after_fuzzing(listener, proc, watch, pubs["tactile/features"], good, tilts)
    assert watch.rejected() > 50
    assert "rejected.tactile/features.header.stamp" in watch.values, watch.values
    alphas = [m.position[0] for m in tilts]
    # every message is answered (the lockstep simulator waits for it), rejected or not
    assert len(alphas) == int(watch.values["received.tactile/features"])
    assert all(math.isfinite(a) and abs(a) <= limit + 1e-12 for a in alphas)


def test_forearm_ik_survives_fuzzing_within_the_joint_limits(tmp_path, limits):
    lower, upper = limits
    with SkinListener() as listener:
        commands = []
        listener.node.create_subscription(JointState, "joint_commands", commands.append, DEEP)
        watch = DiagnosticsWatch(listener, "forearm_ik: state")
        with NodeProcess("forearm_ik", log_path=tmp_path / "ik.log") as proc:
            pubs = fuzz(listener, {
                "controller/forearm_tilt": (JointState,
                                            lambda rng: random_joint_state(rng, ["forearm_tilt"])),
                "forearm/reference": (PoseStamped, random_pose)}, watch, seed=3)
            good = JointState(name=["forearm_tilt"], position=[0.01])
            answer_after_fuzzing(listener, proc, watch, pubs["controller/forearm_tilt"], good,
                                 commands)
    assert watch.rejected() > 50
    assert "rejected.controller/forearm_tilt.name" in watch.values, watch.values
    q = np.array([m.position for m in commands])
    assert len(q) == int(watch.values["received.controller/forearm_tilt"])  # each answered
    assert np.all(np.isfinite(q))
    assert np.all(q >= lower - 1e-9) and np.all(q <= upper + 1e-9)


def test_bottle_sim_survives_fuzzing_and_its_joints_stay_within_limits(tmp_path, limits):
    from tactile_servo.paths import resolve_config_path

    lower, upper = limits
    with SkinListener() as listener:
        watch = DiagnosticsWatch(listener, "bottle_sim: loop")
        with NodeProcess("bottle_sim", [resolve_config_path("bottle_sim.yaml")],
                         {"clock.max_realtime_factor": 1.0},
                         log_path=tmp_path / "sim.log") as proc:
            fuzz(listener, {
                "joint_commands": (JointState,
                                   lambda rng: random_joint_state(rng, ARM_JOINT_NAMES)),
                "sim/bottle_impulse": (Vector3Stamped, random_impulse)}, watch, seed=4)
            before = len(listener.joints)
            assert wait_until(lambda: listener.spin_once(0.01) or
                              len(listener.joints) >= before + 30, 30, poll_s=0.0)  # stepping
            watch.settle(after_s=listener.joints[-1][0])  # the loop status is in sim time
            assert_alive(proc)
    assert watch.rejected() > 50
    assert "rejected.joint_commands.position" in watch.values, watch.values
    q = np.array([j[1] for j in listener.joints])
    assert np.all(np.isfinite(q))
    assert np.all(q >= lower - 0.01) and np.all(q <= upper + 0.01)  # measured: tracking error
