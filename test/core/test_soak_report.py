"""What the soak reports (tactile_servo.bench.soak) on data with known answers: growth in a
node's memory, deadlines missed per minute from the simulator's cumulative count."""
import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message

from tactile_servo.bench.soak import _compare, loop_minutes
from tactile_servo.ros import topics
from tactile_servo.ros.bag import BagWriter
from tactile_servo.ros.codecs import OK, status_array


def test_growth_is_the_mean_of_the_last_window_over_the_first():
    # 10 MB for the first minute, then growing to 20 MB: the last 60 s average 19 MB
    rows = [(t, 10.0 if t <= 60 else 10.0 + 10.0 * (t - 60) / 540) for t in range(0, 601, 10)]
    got = _compare(rows, 60.0, 540.0)
    assert got["first"] == 10.0
    assert got["last"] == pytest.approx(sum(10.0 + 10.0 * (t - 60) / 540
                                            for t in range(540, 601, 10)) / 7)
    assert got["ratio"] == pytest.approx(got["last"] / 10.0) and got["ratio"] > 1.8
    assert _compare([(0, 5.0), (600, 5.0)], 60.0, 540.0)["ratio"] == 1.0  # flat: 1


def test_deadlines_missed_per_minute_are_differences_of_the_cumulative_count(tmp_path):
    """The simulator's loop status once per 10 s of sim time, its missed deadlines counted
    since the start (3 in the first minute, none in the second, 7 in the third): each minute's
    own count, read at the first status at or after its end."""
    writer = BagWriter(tmp_path / "bag", flush_period_s=1e9)
    writer.add_topic(topics.absolute(topics.DIAGNOSTICS), "diagnostic_msgs/msg/DiagnosticArray")
    missed = {0: 0, 30: 1, 60: 3, 90: 3, 120: 3, 150: 8, 180: 10}
    for t in range(0, 181, 10):
        total = max(v for k, v in missed.items() if k <= t)
        status = status_array(Time(sec=t), "bottle_sim" + topics.LOOP_SUFFIX, "bottle_sim", OK,
                              "running", {"sim_time_s": float(t), "missed_deadlines": total,
                                          "answer_p99_ms": 1.0 + t / 60, "e2e_p99_ms": 2.0,
                                          "frames": 250 * t})
        writer.write(topics.absolute(topics.DIAGNOSTICS), serialize_message(status), t * 10**9)
    writer.close()
    rows = loop_minutes(tmp_path / "bag")
    assert [r["minute"] for r in rows] == [1, 2, 3]
    assert [r["missed_in_minute"] for r in rows] == [3, 0, 7]
    assert [r["frames"] for r in rows] == [15000, 30000, 45000]
    assert [r["answer_p99_ms"] for r in rows] == [2.0, 3.0, 4.0]
