"""The latency split from publish times: a bag written with known send times gives exactly the
hops, the scan and the compute the nodes reported."""
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image, JointState

from tactile_servo.analysis.hops import CHAIN, hop_split
from tactile_servo.core.errors import InputError
from tactile_servo.ros import topics
from tactile_servo.ros.bag import BagWriter

MS = 1_000_000


def _stamped(cls, stamp_ns):
    msg = cls()
    msg.header.stamp = Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
    return serialize_message(msg)


def _state(node, values):
    status = DiagnosticStatus(name=node + topics.STATE_SUFFIX, hardware_id=node,
                              values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
    return serialize_message(DiagnosticArray(status=[status]))


def test_the_split_matches_each_frame_down_the_chain(tmp_path):
    w = BagWriter(tmp_path / "bag")
    types = {topics.SKIN_FRAME: ("sensor_msgs/msg/Image", Image),
             topics.FEATURES: ("nav_msgs/msg/Odometry", Odometry),
             topics.TILT: ("sensor_msgs/msg/JointState", JointState),
             topics.JOINT_COMMANDS: ("sensor_msgs/msg/JointState", JointState)}
    for t, (name, _) in types.items():
        w.add_topic(topics.absolute(t), name)
    w.add_topic(topics.DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray")
    wall0 = 1_800_000_000 * 10**9
    for k in range(10):
        frame_stamp = 4 * MS * k
        rows = frame_stamp + 1 * MS  # the contact rows' sample time
        end = frame_stamp + 4 * MS  # the frame's end: its log time
        sent = wall0 + end + 200_000  # published 0.2 ms after its end
        w.write(topics.absolute(topics.SKIN_FRAME), _stamped(Image, frame_stamp), end, sent)
        # hops of 0.5, 1.0 (2.0 on the last frame) and 0.25 ms
        for t, dt in ((topics.FEATURES, 0.5 * MS), (topics.TILT, (2.0 if k == 9 else 1.0) * MS),
                      (topics.JOINT_COMMANDS, 0.25 * MS)):
            sent += int(dt)
            w.write(topics.absolute(t), _stamped(types[t][1], rows), end, sent)
    # the features node's compute report, and one unmatched features message (no frame chain)
    w.write(topics.DIAGNOSTICS, _state("tactile_features", {
        f"compute.{topics.SKIN_FRAME}_p50_ms": 0.3, f"compute.{topics.SKIN_FRAME}_p99_ms": 0.4,
        f"compute.{topics.SKIN_FRAME}.cpu_p50_ms": 0.2,
        f"compute.{topics.SKIN_FRAME}.cpu_p99_ms": 0.3}), 50 * MS, wall0 + 50 * MS)
    w.write(topics.absolute(topics.FEATURES), _stamped(Odometry, 41 * MS), 44 * MS,
            wall0 + 44 * MS)
    w.close()
    split = hop_split(tmp_path / "bag")
    assert split.frames == 10
    assert split.scan_ms == pytest.approx((3.0, 3.0))
    hops = list(split.hops_ms.values())
    assert hops[0] == pytest.approx((0.5, 0.5)) and hops[2] == pytest.approx((0.25, 0.25))
    assert hops[1][0] == pytest.approx(1.0) and 1.0 < hops[1][1] < 2.0
    assert split.compute_ms == {topics.SKIN_FRAME: (0.3, 0.4)}
    rows = split.rows()
    assert rows[1]["stage"] == f"{CHAIN[0]} -> {CHAIN[1]}"
    assert rows[1]["transport_p50_ms"] == pytest.approx(0.5 - 0.2)


def test_a_bag_without_publish_times_is_refused(tmp_path):
    w = BagWriter(tmp_path / "bag")
    w.add_topic(topics.absolute(topics.SKIN_FRAME), "sensor_msgs/msg/Image")
    w.write(topics.absolute(topics.SKIN_FRAME), _stamped(Image, 0), 4 * MS)
    w.close()
    with pytest.raises(InputError, match="publish_times"):
        hop_split(tmp_path / "bag")


def test_the_table_takes_each_variants_median_over_its_rounds_per_load():
    from tactile_servo.bench.hops import table

    def row(variant, missed, fell=False, load="idle"):
        return {"variant": variant, "load": load, "missed_percent": missed, "missed_slow_percent": missed / 2,
                "missed_early_percent": 1.0, "answer_p50_ms": 2.0, "answer_p99_ms": missed,
                "publish_lag_p99_ms": 1.0, "bottle_fell": fell,
                "cpu_percent": {"a": 50.0, "b": missed}}

    rows = [row("base", 40.0), row("intra", 10.0), row("base", 60.0, True), row("intra", 30.0),
            row("base", 50.0), row("base", 5.0, load="loaded")]
    base, intra, loaded = table(rows)
    assert (loaded["variant"], loaded["load"], loaded["rounds"]) == ("base", "loaded", 1)
    assert loaded["missed_percent"] == 5.0 and base["load"] == "idle"
    assert base["variant"] == "base" and base["rounds"] == 3 and base["falls"] == 1
    assert base["missed_percent"] == 50.0 and base["missed_range"] == (40.0, 60.0)
    assert base["cpu_total_percent"] == 100.0
    assert intra["missed_percent"] == 20.0 and intra["answer_p99_ms"] == 20.0
