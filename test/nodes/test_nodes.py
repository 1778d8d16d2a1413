"""tactile_features, pid_controller and forearm_ik as processes, fed bad input by this test."""
import math

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, JointState, PointCloud2

from tactile_servo.core.bottle.features import TactileFeatures
from tactile_servo.core.skin_layout import SkinCalibration, SkinLayout
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.codecs import (features_message, from_time, image_32fc1, layout_cloud,
                                      read_features_message, to_time)
from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, wait_until

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def publish_layout(listener, row_skew=True):
    """The latched skin/layout the simulator would publish (shipped calibration); row sample
    offsets of a 300 Hz scan, or all zero (scan.row_skew false)."""
    layout = SkinLayout.load(resolve_config_path("skin/forearm_layout.yaml"))
    cal = SkinCalibration.load(resolve_config_path("skin/forearm_calibration.csv"), layout)
    rows, cols = layout.cell_index
    offsets = layout.row_sample_offsets(1 / 300)[rows] if row_skew else np.zeros(layout.count)
    pub = listener.node.create_publisher(PointCloud2, "skin/layout", LATCHED)
    pub.publish(layout_cloud(cal.positions_m, rows, cols, offsets, cal.dead, "forearm_skin",
                             to_time(0.0)))
    return pub, offsets


class Harness:
    def __init__(self, listener, pub_topic, pub_type, sub_topic, sub_type):
        self.listener = listener
        self.received = []
        self.pub = listener.node.create_publisher(pub_type, pub_topic, QOS)
        self.sub = listener.node.create_subscription(sub_type, sub_topic, self.received.append,
                                                     QOS)

    def wait_connected(self, node: str):
        """Both ways: ``node`` reads what we send (it says so on /diagnostics), we read what
        it sends."""
        self.listener.wait_subscribed(f"{node}: state", self.pub)
        assert wait_until(lambda: self.listener.spin_once(0.01)
                          or self.sub.get_publisher_count() > 0, 30, poll_s=0.0)

    def send(self, msg):
        """Publish ``msg`` and return the one reply it gets (the node answers in order)."""
        before = len(self.received)
        self.pub.publish(msg)
        assert wait_until(lambda: self.listener.spin_once(0.01) or len(self.received) > before,
                          10.0, poll_s=0.0), "no reply"
        assert len(self.received) == before + 1, "more than one reply"
        return self.received[-1]

    def send_unanswered(self, bad: list, good):
        """Publish every message of ``bad``, then ``good``; return the replies that came in
        the meantime. The node answers in order, so a reply to any bad message would arrive
        before (or as) the reply to ``good``: none may."""
        before = len(self.received)
        for msg in bad:
            self.pub.publish(msg)
        self.pub.publish(good)
        assert wait_until(lambda: self.listener.spin_once(0.01) or len(self.received) > before,
                          10.0, poll_s=0.0), "no reply to the good message"
        return self.received[before:]


def line_frame(stamp, row=20, value=0.2):
    img = np.zeros((45, 16), dtype=np.float32)
    img[row - 1:row + 2, 1:15] = value
    msg = image_32fc1(img)
    msg.header.stamp = to_time(stamp)
    return msg


def test_features_node_rejects_bad_frames_and_keeps_going(tmp_path):
    with SkinListener() as listener:
        h = Harness(listener, "skin/frame", Image, "tactile/features", Odometry)
        publish_layout(listener)
        with NodeProcess("tactile_features", log_path=tmp_path / "f.log") as proc:
            h.wait_connected("tactile_features")
            good = h.send(line_frame(0.01))
            assert read_features_message(good).in_contact
            assert good.pose.pose.position.x == pytest.approx(0.0225 + 0.005 * 20, abs=2e-3)
            bad_encoding = line_frame(0.02)
            bad_encoding.encoding = "mono8"
            small = image_32fc1(np.zeros((10, 16), dtype=np.float32))
            nan = line_frame(0.03)
            data = np.frombuffer(bytes(nan.data), np.float32).copy()
            data[5 * 16 + 3] = np.nan
            nan.data = data.tobytes()
            replies = h.send_unanswered([bad_encoding, small, nan], line_frame(0.04))
            # one reply, to the good frame (stamped within its frame period): still running
            assert len(replies) == 1, [from_time(r.header.stamp) for r in replies]
            assert 0.04 <= from_time(replies[0].header.stamp) < 0.04 + 1 / 300
            proc.stop()
    out = proc.output()
    for field in ("encoding", "height", "data"):
        assert f"field '{field}'" in out, (field, out)


def test_features_are_stamped_with_the_row_times_the_layout_message_gives(tmp_path):
    """The layout message is the one source of truth for the scan timing: with row skew off
    (all offsets 0) a feature carries its frame's stamp, with it on the rows' sample time."""
    stamps = {}
    for skew in (False, True):
        with SkinListener() as listener:
            h = Harness(listener, "skin/frame", Image, "tactile/features", Odometry)
            _, offsets = publish_layout(listener, row_skew=skew)
            with NodeProcess("tactile_features", log_path=tmp_path / f"f{skew}.log"):
                h.wait_connected("tactile_features")
                stamps[skew] = from_time(h.send(line_frame(1.0, row=22)).header.stamp) - 1.0
    assert stamps[False] == pytest.approx(0.0, abs=2e-9)
    # rows 21-23 are the 7th-9th of the second 15-row block: sampled 7/15 of a frame late
    assert stamps[True] == pytest.approx(7 / 15 / 300, abs=0.5 / 15 / 300)


def features(stamp, c, v, contact=True):
    return features_message(TactileFeatures(stamp, contact, c, 0.0, v, 1.0, 1e-4, 4))


def test_pid_node_never_publishes_nan_or_beyond_its_limit(tmp_path):
    with SkinListener() as listener:
        h = Harness(listener, "tactile/features", Odometry, "controller/forearm_tilt", JointState)
        with NodeProcess("pid_controller", overrides={"pid.alpha_limit_rad": 0.1},
                         log_path=tmp_path / "p.log") as proc:
            h.wait_connected("pid_controller")
            outs = [h.send(features(0.01, 0.20, 0.5)),  # far off: saturates
                    h.send(features(0.02, math.nan, 0.0)),
                    h.send(features(0.03, 0.13, math.inf)),
                    h.send(features(0.005, 0.13, 0.0)),  # stamp before the last accepted one
                    h.send(features(0.04, 0.13, 0.0, contact=False))]
            proc.stop()
    alphas = [o.position[0] for o in outs]
    assert all(math.isfinite(a) and abs(a) <= 0.1 for a in alphas)
    # the first step is rate-limited (2 rad/s default, 1/300 s)
    assert alphas[0] == pytest.approx(2.0 / 300) and alphas[1:4] == [alphas[0]] * 3
    out = proc.output()
    for field in ("pose.pose.position.x", "twist.twist.linear.x", "header.stamp"):
        assert f"field '{field}'" in out, (field, out)


def tilt(stamp, alpha, name="forearm_tilt"):
    msg = JointState(name=[name], position=[alpha])
    msg.header.stamp = to_time(stamp)
    return msg


def test_ik_node_holds_the_last_valid_command_on_bad_input(tmp_path):
    with SkinListener() as listener:
        h = Harness(listener, "controller/forearm_tilt", JointState, "joint_commands", JointState)
        with NodeProcess("forearm_ik", log_path=tmp_path / "ik.log") as proc:
            h.wait_connected("forearm_ik")
            first = h.send(tilt(0.01, 0.001))
            held = np.array(first.position)
            for msg in (tilt(0.02, math.nan), tilt(0.03, 1.2), tilt(0.04, 0.01, name="elbow")):
                out = h.send(msg)
                assert out is not None and np.array_equal(out.position, held)
                assert out.header.stamp == msg.header.stamp  # the lockstep answer still comes
            moved = h.send(tilt(0.05, 0.002))
            proc.stop()
    assert list(first.name)[:5] == ["shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow",
                                    "forearm_roll"]
    assert not np.array_equal(moved.position, held)
    assert np.all(np.isfinite(moved.position))
    out = proc.output()
    # NaN and 1.2 rad name the same field: logged once within the throttle second
    assert "field 'position[0]'" in out and "field 'name'" in out and "(3 so far)" in out


def test_ddmpc_node_never_publishes_nan_and_reports_its_solves(tmp_path):
    from std_msgs.msg import Float64MultiArray

    from tactile_servo.ros.codecs import read_ddmpc_status

    with SkinListener() as listener:
        h = Harness(listener, "tactile/features", Odometry, "controller/forearm_tilt", JointState)
        status = []
        listener.node.create_subscription(Float64MultiArray, "controller/ddmpc_status",
                                          status.append, QOS)
        with NodeProcess("ddmpc_controller", overrides={
                "controller.sample_every": 1,
                "controller.ddmpc.enforce_time_budget": False},  # a loaded machine: no fallback
                         log_path=tmp_path / "d.log") as proc:
            h.wait_connected("ddmpc_controller")
            # at the dataset's 250 Hz (the controller refuses data of another rate)
            dt = 1.0 / 250.0
            good = [h.send(features(dt * k, 0.135, 0.01)) for k in range(1, 7)]
            bad = [h.send(features(7 * dt, math.nan, 0.0)),
                   h.send(features(8 * dt, 0.13, math.inf)),
                   h.send(features(5.5 * dt, 0.13, 0.0))]  # stamp before the last accepted one
            lost = h.send(features(9 * dt, 0.13, 0.0, contact=False))
            assert wait_until(lambda: listener.spin_once(0.01) or len(status) >= 3, 10.0,
                              poll_s=0.0), status
            # the solver's own status text: in the node's state on /diagnostics
            assert wait_until(lambda: listener.spin_once(0.01) or listener.statuses.get(
                "ddmpc_controller: state", {}).get("solver_status") == "DAQP_SOLVED", 10.0,
                poll_s=0.0), listener.statuses.get("ddmpc_controller: state")
            proc.stop()
    alphas = [o.position[0] for o in good + bad + [lost]]
    assert all(math.isfinite(a) and abs(a) <= 0.25 for a in alphas)
    assert [o.position[0] for o in bad] == [good[-1].position[0]] * 3
    # n = 4 samples of history, then a solve per sample: the bottle is 5 mm towards the wrist,
    # so the plan tilts the wrist up (positive alpha) to roll it back
    assert good[-1].position[0] > 0.0
    assert status, "no status published"
    keys = read_ddmpc_status(status[-1])  # numbers, named by the array's dimension label
    assert {"status", "ok", "iterations", "solve_time_ms", "slack_ratio"} <= set(keys)
    assert keys["status"].startswith("SOLVED"), keys  # maybe SOLVED_OVER_TIME_BUDGET
    assert keys["ok"] is True and keys["iterations"] > 0 and keys["solve_time_ms"] > 0.0
    assert keys["t"] in {from_time(o.header.stamp) for o in good + [lost]}  # a feature's stamp
    out = proc.output()
    for field in ("pose.pose.position.x", "twist.twist.linear.x", "header.stamp"):
        assert f"field '{field}'" in out, (field, out)


def test_ddmpc_node_refuses_a_missing_dataset_naming_the_parameter(tmp_path):
    proc = NodeProcess("ddmpc_controller", overrides={"dataset_file": str(tmp_path / "no.npz")},
                       log_path=tmp_path / "d.log")
    code = proc.wait(60)
    out = proc.output()
    proc.stop()
    assert code == 2, out
    assert "'dataset_file'" in out and "no.npz" in out, out


def test_ik_node_levels_the_forearm_on_a_stale_command_and_resumes(tmp_path):
    """Sim time from this test's /clock: tilts up to 1.01 s, then the clock jumps past the
    timeout and runs on in 10 ms steps without a new tilt: the node levels the forearm on its
    own at the levelling rate, stamped with its clock, until a fresh tilt comes, which the
    forearm then follows. The reference is the core commander beside the node, fed the same
    tilts and levelling instants."""
    from rosgraph_msgs.msg import Clock

    from tactile_servo.core.bottle.forearm_ik import ForearmCommander, StaleCommandConfig
    from tactile_servo.ros.codecs import read_tilt_message
    from tactile_servo.spec.bottle_nodes import ForearmIkParams

    stale = StaleCommandConfig(timeout_s=0.05)
    core = ForearmCommander(ForearmIkParams(stale=stale))  # the node's, beside it
    ik = core.ik
    resumed_tilt = -0.04  # a fresh tilt off level (and the other side of it): within the limit
    # stale from 1.06 s; one clock step per check period, each answered before the next: a
    # burst of clock steps can make the node's timer skip one (rclpy's EventsExecutor)
    instants = [1.065 + 0.01 * k for k in range(24)]  # up to 1.295 s
    with SkinListener() as listener:
        h = Harness(listener, "controller/forearm_tilt", JointState, "joint_commands", JointState)
        clock = listener.node.create_publisher(Clock, "/clock", QOS)
        with NodeProcess("forearm_ik", overrides={"use_sim_time": True,
                                                  "stale.timeout_s": stale.timeout_s,
                                                  "stale.check_period_s": 0.01},
                         log_path=tmp_path / "ik.log") as proc:
            h.wait_connected("forearm_ik")
            assert wait_until(lambda: listener.spin_once(0.01) or clock.get_subscription_count()
                              > 0, 30, poll_s=0.0)
            clock.publish(Clock(clock=to_time(1.0)))
            sent = [tilt(1.0 + k / 300, 0.05) for k in range(4)]
            for msg in sent:  # the forearm reaches 0.05 rad (velocity-limited per command)
                first = h.send(msg)
            before = len(h.received)
            for t in instants:  # the clock runs on, no tilt comes
                now = to_time(t)
                # rclpy reads /clock best effort: the same time again until the reply comes
                # (a repeated time is no clock step: it changes nothing in the node)
                assert wait_until(lambda: clock.publish(Clock(clock=now))
                                  or listener.spin_once(0.01) or any(
                    m.header.stamp == now for m in h.received[before:]), 30, poll_s=0.0), (
                    t, [from_time(m.header.stamp) for m in h.received[before:]])
            own = h.received[before:]
            fresh_tilts = [tilt(1.3 + k / 300, resumed_tilt) for k in range(4)]
            fresh = [h.send(msg) for msg in fresh_tilts]  # one reply each: nothing stale after
            proc.stop()
    stamps = [from_time(m.header.stamp) for m in own]
    # levelling commands at the clock steps once stale (each answered), in order, none else
    assert sorted(set(stamps)) == [from_time(to_time(t)) for t in instants]
    assert stamps == sorted(stamps)
    assert min(stamps) > 1.01 + stale.timeout_s - 1e-9  # none before the last command was stale
    tilts = [ik.tilt(np.array(m.position)) for m in own]
    start, stale_from = ik.tilt(np.array(first.position)), 1.0 + 3 / 300 + stale.timeout_s
    # towards level at the configured rate (0.5 rad/s), from when the command went stale
    expected = [max(start - stale.level_rate_rad_s * (t - stale_from), 0.0) for t in stamps]
    assert tilts == pytest.approx(expected, abs=1e-4)
    assert sum(0.0 < t < start - 1e-3 for t in tilts) >= 5  # on the way, not only at the ends
    assert abs(tilts[-1]) < 1e-6  # level by 1.2 s (0.05 rad at 0.5 rad/s)

    # every joint command is the core's, fed the same tilts, a levelling step at each instant
    # the node levelled (its clock, read in nanoseconds as the node does) and the fresh tilts
    def command(msg):
        alpha, _, stamp_s = read_tilt_message(msg)
        return core.command(alpha, stamp_s).copy()

    reference = [command(msg) for msg in sent][-1:]  # the one answered by ``first``
    reference += [core.level((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec) * 1e-9).copy()
                  for m in own]
    reference += [command(msg) for msg in fresh_tilts]
    replies = [first] + own + fresh
    assert np.array([m.position for m in replies]) == pytest.approx(np.array(reference),
                                                                    abs=1e-9)
    # resumed: the forearm leaves level towards the fresh tilt, velocity-limited per command,
    # and reaches it with the elbow point where it was
    resumed = [ik.tilt(np.array(m.position)) for m in fresh]
    assert resumed[0] < -1e-3 and all(b <= a for a, b in zip(resumed, resumed[1:]))
    assert resumed[-1] == pytest.approx(resumed_tilt, abs=1e-6)
    assert ik.forward(np.array(fresh[-1].position))[0] == pytest.approx(
        ik.reference_position, abs=1e-6)
    out = proc.output()
    assert "stale" in out and "resumed" in out, out
