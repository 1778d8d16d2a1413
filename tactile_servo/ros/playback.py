"""When ``bag_replay`` publishes what: the playback schedule of a bag (no ROS).

Messages keep their log-time order; the one ``d`` nanoseconds of log time after the first
played message (plus the start offset) is due ``d / rate`` seconds after playing started, so a
rate of 0.5 plays at half speed. With ``clock_hz`` > 0, ``/clock`` ticks from that first log
time every ``1 / clock_hz`` seconds of log time, each tick due as a message would be and
before the messages it does not pass (``ros2 bag play --clock``). A rate of 0 means as fast as
possible: nothing is due at a time.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Iterator

__all__ = ["Due", "playback_schedule"]


@dataclass(frozen=True)
class Due:
    """One thing to publish: a message (``message``) or a /clock tick (``message`` None) at
    its log time, due ``wall_s`` seconds after playing started (None: at once)."""

    log_time_ns: int
    wall_s: float | None
    message: Any = None


def playback_schedule(messages: Iterable[Any], rate: float, start_offset_s: float = 0.0,
                      clock_hz: float = 0.0) -> Iterator[Due]:
    """The schedule of ``messages`` (each with ``log_time_ns``, in log-time order)."""
    start_ns: int | None = None
    next_clock_ns = 0
    clock_step_ns = int(1e9 / clock_hz) if clock_hz > 0 else 0

    def due(log_time_ns: int) -> float | None:
        return (log_time_ns - start_ns) * 1e-9 / rate if rate > 0 else None

    for m in messages:
        if start_ns is None:
            start_ns = m.log_time_ns + int(start_offset_s * 1e9)
            next_clock_ns = start_ns
        if m.log_time_ns < start_ns:
            continue
        while clock_step_ns and next_clock_ns <= m.log_time_ns:
            yield Due(next_clock_ns, due(next_clock_ns))
            next_clock_ns += clock_step_ns
        yield Due(m.log_time_ns, due(m.log_time_ns), m)
