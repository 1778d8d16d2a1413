"""bottle_sim as a process (its installed executable, as ros2 run starts it), watched from here."""
import math
import re
import signal

import numpy as np
import pytest
from geometry_msgs.msg import Vector3Stamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, wait_until

PARAMS = [resolve_config_path("bottle_sim.yaml")]
ALL_TOPICS = ["skin/frame", "skin/layout", "joint_states", "sim/contact_truth", "/clock"]


def run_node(tmp_path, name, **overrides):
    return NodeProcess("bottle_sim", PARAMS, overrides, log_path=tmp_path / f"{name}.log")


SIM_STATUS = "bottle_sim: loop"  # the simulator's loop status on /diagnostics


def spin_until_exit(listener, proc, timeout_s, received):
    """Until the node has ended and ``received()`` says its last messages are in."""
    assert wait_until(lambda: listener.spin_once(0.01) or proc.poll() is not None, timeout_s,
                      poll_s=0.0), "node did not finish"
    assert wait_until(lambda: listener.spin_once(0.01) or received(), 30, poll_s=0.0), \
        "the node's last messages did not arrive"


def test_frames_layout_truth_and_clock_reach_another_process(tmp_path):
    with SkinListener() as listener:
        proc = run_node(tmp_path, "frames", **{"clock.duration_s": 1.0,
                                               "clock.max_realtime_factor": 2.0,
                                               "clock.start_when_subscribed": ALL_TOPICS})
        spin_until_exit(listener, proc, 60, lambda: len(listener.frames) == 300
                        and len(listener.truth) == len(listener.joints) == len(listener.clock)
                        == 300)
        assert proc.stop() == 0, proc.output()
        d = listener.arrays()
    assert len(d["frames"]) == 300  # reliable: every frame of 1 s at 300 Hz
    assert d["frames"].shape[1:] == (45, 16) and d["frames"].dtype == np.float32
    assert np.allclose(np.diff(d["frame_t"]), 1 / 300, atol=2e-9)
    assert d["layout_xy"].shape == (706, 2) and d["layout_mask"].sum() == 706
    assert d["layout_offsets"].max() == pytest.approx(14 / 15 / 300, rel=1e-5)
    assert len(d["truth_t"]) == 300 and np.all(np.abs(d["truth_c"] - 0.13) < 0.01)
    assert len(listener.joints) == 300
    assert listener.clock[-1] == pytest.approx(1.0) and len(listener.clock) == 300
    # the frame is the contact's: its force sits at the true position (the loaded tactels' centre,
    # as the features take it: the read-out's line and controller offsets load every tactel a
    # little, which pulls an unthresholded centre towards the middle of the sheet)
    frame = d["frames"][-1][d["layout_mask"]]
    frame = np.where(frame > 0.02, frame, 0.0)  # the features' default threshold_n
    cop = (frame @ d["layout_xy"][:, 0]) / frame.sum()
    assert abs(cop - d["truth_c"][-1]) < 2e-3


@pytest.mark.parametrize("override, fragment", [
    ({"sim.skin.readout.noise_counts": -1.0}, r"'sim\.skin\.readout\.noise_counts'.*\[0, 100000\]"),
    ({"clock.mode": "fast"}, r"'clock\.mode'.*'lockstep', 'realtime'"),
    ({"sim.skin.readout.noise": 3.0}, r"'sim\.skin\.readout\.noise'.*unknown parameter"),
    ({"sim.world.physics.rate_hz": "fast"}, r"'sim\.world\.physics\.rate_hz'.*float"),
    ({"sim.world.arm.initial_positions_rad": [0.0, 1.0]},
     r"'sim\.world\.arm\.initial_positions_rad'.*7 values"),
    ({"sim.world.arm.initial_positions_rad": [0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0]},
     r"'sim\.world\.arm\.initial_positions_rad\[3\]'.*\[-0\.6, 2\] rad"),
    ({"sim.world.physics.rate_hz": 1000.0}, r"'sim\.skin\.scan\.frame_rate_hz'.*1000 Hz"),
    ({"clock.start_when_subscribed": ["skin/frames"]},
     r"'clock\.start_when_subscribed'.*topics this node publishes"),
])
def test_invalid_parameters_stop_the_node_naming_the_parameter(tmp_path, override, fragment):
    proc = run_node(tmp_path, "bad_param", **override)
    code = proc.wait(60)
    out = proc.output()
    proc.stop()
    assert code == 2, out
    assert re.search(fragment, out), out


def test_bad_commands_are_rejected_and_the_last_valid_one_is_held(tmp_path):
    """Deterministic: the lockstep handshake holds the sim at its first frame until a command
    stamped past it arrives, and that release is sent after every bad message was seen
    rejected (commands come in order from one publisher; the push's rejection is awaited in
    the node's log)."""
    from tactile_servo.ros.codecs import to_time

    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    with SkinListener() as listener:
        pub = listener.node.create_publisher(JointState, "joint_commands", reliable)
        push = listener.node.create_publisher(Vector3Stamped, "sim/bottle_impulse", reliable)
        proc = run_node(tmp_path, "commands", **{"clock.duration_s": 3.0,
                                                 "clock.wait_for_command": True,
                                                 "clock.command_timeout_s": 600.0,
                                                 "clock.start_when_subscribed": ["joint_states"]})
        listener.wait_subscribed(SIM_STATUS, pub)
        listener.wait_subscribed(SIM_STATUS, push)
        bad = Vector3Stamped()
        bad.vector.x = math.inf
        push.publish(bad)
        assert wait_until(lambda: listener.spin_once(0.01) or "vector.x" in proc.output(), 30,
                          poll_s=0.0), proc.output()

        def send(names, positions, stamp_s=0.0):
            msg = JointState(name=names, position=positions)
            msg.header.stamp = to_time(stamp_s)
            pub.publish(msg)

        send(["elbow"], [0.75])
        for names, positions in ([["elbow"], [math.nan]], [["knee"], [0.1]],
                                 [["elbow", "wrist_yaw"], [0.7]], [["elbow"], [3.0]],
                                 [[], []]):
            send(names, positions)
        send(["wrist_yaw"], [0.0], stamp_s=1000.0)  # valid; answers every frame: the release
        spin_until_exit(listener, proc, 120, lambda: len(listener.joints) == 900)
        assert proc.stop() == 0
    out = proc.output()
    for field in ("position[0]", "name[0]", "position'", "name'"):
        assert f"field '{field}" in out, (field, out)
    assert "vector.x" in out
    assert "6 rejected messages" in out and "0 command timeouts" in out
    elbow = [q[3] for _, q in listener.joints[-30:]]
    assert np.allclose(elbow, 0.75, atol=2e-3)  # held at the valid command, not 3.0 or NaN


def test_impulse_topic_pushes_the_bottle(tmp_path):
    """Deterministic: the lockstep handshake holds the sim at its first frame; the release
    (a command answering every frame) is sent once the node has logged the push."""
    from tactile_servo.ros.codecs import to_time

    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    with SkinListener() as listener:
        push = listener.node.create_publisher(Vector3Stamped, "sim/bottle_impulse", reliable)
        release = listener.node.create_publisher(JointState, "joint_commands", reliable)
        proc = run_node(tmp_path, "impulse", **{"clock.duration_s": 2.0,
                                                "clock.wait_for_command": True,
                                                "clock.command_timeout_s": 600.0,
                                                "clock.start_when_subscribed":
                                                    ["sim/contact_truth"]})
        listener.wait_subscribed(SIM_STATUS, push)
        listener.wait_subscribed(SIM_STATUS, release)
        msg = Vector3Stamped()
        msg.header.frame_id = "forearm_skin"
        msg.vector.x = 0.02
        push.publish(msg)
        assert wait_until(lambda: listener.spin_once(0.01) or "push of" in proc.output(), 30,
                          poll_s=0.0), proc.output()
        go = JointState(name=["wrist_yaw"], position=[0.0])
        go.header.stamp = to_time(1000.0)
        release.publish(go)
        spin_until_exit(listener, proc, 120, lambda: len(listener.truth) == 600)
        assert proc.stop() == 0
    assert "0 command timeouts" in proc.output()
    # the sim holds at 0 until this listener reads its truth (start_when_subscribed), so the
    # push, taken meanwhile, acts at its first step: from rest, the world's initial state
    v = np.array([0.0] + [t[2] for t in sorted(listener.truth)])
    jump = np.diff(v).max()  # the push acts within one physics step
    assert jump == pytest.approx(0.02 / (1.5 * 0.5), rel=0.15)


def test_sigint_stops_a_free_running_node_cleanly(tmp_path):
    with SkinListener() as listener:
        proc = run_node(tmp_path, "sigint")  # duration 0: runs until shut down
        assert wait_until(lambda: listener.spin_once(0.01) or len(listener.frames) > 30, 60,
                          poll_s=0.0)
        code = proc.stop(timeout_s=60)
    assert code == 0, proc.output()
    assert proc.stopped_by == signal.SIGINT  # not the SIGTERM or SIGKILL that would follow
    assert "stopped at sim time" in proc.output()


def test_the_loop_timing_keeps_a_bounded_window_and_counts_the_whole_run():
    """However long the run, the latency percentiles cover the last ``window`` answered frames
    (memory and the summary's cost stay flat), while the counts cover every frame."""
    from sim_bridge.sim_node import LoopTiming

    timing = LoopTiming(window=5)
    for k in range(20):
        timing.next_frame()
        timing.published(0.004 * k, 0.004 * (k + 1))
        if k != 7:  # one frame left unanswered: a missed deadline
            timing.command(0.004 * k)
    timing.next_frame()
    summary = timing.summary()
    assert summary["frames"] == 20 and summary["answered_frames"] == 19
    assert summary["missed_deadlines"] == 1
    assert summary["latency_window_frames"] == 5 and len(timing.e2e) == 5


def test_a_late_answer_counts_in_the_latency_and_its_miss_is_put_down_to_its_cause(monkeypatch):
    """The answer latency covers late answers too (not only the punctual ones), and each miss
    is attributed: an answer slower than the frame period, or a next frame that came early."""
    import sim_bridge.sim_node as sim_node

    wall = [0.0]
    monkeypatch.setattr(sim_node.time, "perf_counter", lambda: wall[0])
    timing = sim_node.LoopTiming(period_s=0.004)
    # frame 0 on time, answered after 1 ms
    timing.next_frame(); timing.published(0.000, 0.004, 0.0)
    wall[0] = 0.001; timing.command(0.000)
    # frame 1 published 3 ms late; frame 2 on schedule 1 ms later, before the answer to 1
    wall[0] = 0.007; timing.next_frame(); timing.published(0.004, 0.008, 0.003)
    wall[0] = 0.008; timing.next_frame(); timing.published(0.008, 0.012, 0.0)
    wall[0] = 0.0095; timing.command(0.004)  # answers frame 1 after 2.5 ms: within the period
    # frame 2's answer takes 5 ms: after frame 3, and slower than the period
    wall[0] = 0.012; timing.next_frame(); timing.published(0.012, 0.016, 0.0)
    wall[0] = 0.013; timing.command(0.012)  # one command answers frames 2 and 3
    s = timing.summary()
    assert s["frames"] == 4 and s["missed_deadlines"] == 2 and s["answered_frames"] == 2
    assert s["late_answers"] == 2 and s["missed_slow_answer"] == 1
    assert s["missed_early_next"] == 1 and s["missed_unanswered"] == 0
    assert sorted(round(a * 1e3, 6) for a in timing.answer.values) == [1.0, 1.0, 2.5, 5.0]
    assert s["publish_lag_max_ms"] == 3.0
