"""The command lines' number types: each argument that takes a number says its kind and range,
and argparse refuses anything else (NaN, infinities, out of range, not a number) in one line
naming the argument, before anything runs. No ROS.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

__all__ = ["Number", "Numbers", "SECONDS", "SECONDS_OR_ZERO", "METRES", "POSITIVE", "NONNEGATIVE",
           "FINITE", "COUNT", "COUNT_OR_ZERO", "SEED", "WORKERS", "CPU"]


@dataclass(frozen=True)
class Number:
    """An argparse ``type``: a finite ``int`` or ``float`` within ``low`` .. ``high``
    (None: unbounded; ``low_open``: ``low`` itself excluded)."""

    kind: type = float
    low: float | None = None
    high: float | None = None
    low_open: bool = False

    @property
    def __name__(self) -> str:  # argparse names the type in its messages
        return "integer" if self.kind is int else "number"

    def allowed(self) -> str:
        what = "an integer" if self.kind is int else "a finite number"
        low, high = (None if v is None else f"{self.kind(v)}" if self.kind is int else f"{v:g}"
                     for v in (self.low, self.high))
        if low is not None and high is not None:
            return f"{what} in {'(' if self.low_open else '['}{low}, {high}]"
        if low is not None:
            return f"{what} {'>' if self.low_open else '>='} {low}"
        if high is not None:
            return f"{what} <= {high}"
        return what

    def accepts(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            return False
        return self.high is None or value <= self.high

    def __call__(self, text: str) -> int | float:
        try:
            value = self.kind(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{text!r} is not {self.allowed()}") from None
        if not self.accepts(float(value)):
            raise argparse.ArgumentTypeError(f"{text!r} is not {self.allowed()}")
        return value


@dataclass(frozen=True)
class Numbers:
    """An argparse ``type``: a non-empty comma-separated list of :class:`Number` values."""

    each: Number

    @property
    def __name__(self) -> str:
        return "list"

    def __call__(self, text: str) -> list:
        parts = text.split(",")
        try:
            if not text.strip() or any(not p.strip() for p in parts):
                raise argparse.ArgumentTypeError(text)
            return [self.each(p.strip()) for p in parts]
        except argparse.ArgumentTypeError:
            kind = "integers" if self.each.kind is int else "numbers"
            raise argparse.ArgumentTypeError(
                f"{text!r}: comma-separated {kind}, each {self.each.allowed()[len('an '):]}"
                if self.each.kind is int else
                f"{text!r}: comma-separated {kind}, each {self.each.allowed()[len('a '):]}"
            ) from None


SECONDS = Number(float, 0.0, 86_400.0, low_open=True)  # a duration, a timeout, a period
SECONDS_OR_ZERO = Number(float, 0.0, 86_400.0)  # a start time, a drain that may be none
METRES = Number(float, 0.0, 10.0, low_open=True)  # a length on the robot
POSITIVE = Number(float, 0.0, low_open=True)
NONNEGATIVE = Number(float, 0.0)
FINITE = Number(float)
COUNT = Number(int, 1, 1_000_000)  # runs, steps, samples, workers' tasks
COUNT_OR_ZERO = Number(int, 0, 1_000_000)  # where 0 means none or "from the data"
SEED = Number(int, 0, 2**31 - 1)
WORKERS = Number(int, 1, 64)
CPU = Number(int, 0, 1023)
