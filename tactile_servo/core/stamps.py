"""Time stamps as ROS messages carry them: whole seconds and nanoseconds (no ROS import).

One definition for the message codecs (:mod:`tactile_servo.ros.codecs`) and the in-process
loop, which passes its stamps through :func:`wire_stamp` so that both see the same numbers.
"""
from __future__ import annotations

__all__ = ["split_stamp", "join_stamp", "wire_stamp"]


def split_stamp(t_s: float) -> tuple[int, int]:
    """(sec, nanosec) of ``t_s`` [s], nanoseconds rounded."""
    sec = int(t_s // 1)
    return sec, min(int(round((t_s - sec) * 1e9)), 999_999_999)


def join_stamp(sec: int, nanosec: int) -> float:
    return sec + nanosec * 1e-9


def wire_stamp(t_s: float) -> float:
    """``t_s`` as it reads after a trip through a message header."""
    return join_stamp(*split_stamp(t_s))
