"""bag_replay's schedule (tactile_servo.ros.playback): what is due when, at any rate, with and
without /clock, from a start offset; the node publishes on exactly these times."""
from dataclasses import dataclass

import pytest

from tactile_servo.ros.playback import playback_schedule


@dataclass(frozen=True)
class Logged:
    log_time_ns: int
    topic: str = "/skin/frame"


MS = 1_000_000
BAG = [Logged(1000 * MS + 20 * MS * k) for k in range(5)]  # 1.00 .. 1.08 s, 20 ms apart


@pytest.mark.parametrize("rate", [0.5, 1.0, 2.0])
def test_each_message_is_due_its_log_time_since_the_first_over_the_rate(rate):
    due = list(playback_schedule(BAG, rate))
    assert [d.message for d in due] == BAG
    assert [d.wall_s for d in due] == pytest.approx([0.02 * k / rate for k in range(5)])


def test_rate_zero_makes_nothing_wait():
    due = list(playback_schedule(BAG, 0.0, clock_hz=100.0))  # ticks at 1.00 .. 1.08 s: 9
    assert [d.wall_s for d in due] == [None] * (len(BAG) + 9)


def test_the_clock_ticks_on_log_time_before_the_messages_it_does_not_pass():
    due = list(playback_schedule(BAG, 0.5, clock_hz=40.0))  # a tick every 25 ms of log time
    kinds = ["clock" if d.message is None else "msg" for d in due]
    assert kinds == ["clock", "msg", "msg", "clock", "msg", "clock", "msg", "clock", "msg"]
    ticks = [d for d in due if d.message is None]
    assert [d.log_time_ns for d in ticks] == [1000 * MS + 25 * MS * k for k in range(4)]
    assert [d.wall_s for d in ticks] == pytest.approx([0.05 * k for k in range(4)])  # x 1 / 0.5


def test_a_start_offset_skips_that_much_log_time_and_counts_from_there():
    due = list(playback_schedule(BAG, 1.0, start_offset_s=0.03))
    assert [d.message for d in due] == BAG[2:]  # 1.04 s on
    assert [d.wall_s for d in due] == pytest.approx([0.01, 0.03, 0.05])  # from 1.03 s
