"""What every tactile servo shares: the feature sample it reads, the gate that admits it, and the
interface the PID, the DDMPC (and the Jacobian servo) implement. No ROS.

A controller node and the in-process loop (``sim_bridge.in_process``) both do, per feature sample::

    sample = gate.admit(stamp_s, in_contact, position_m, velocity_m_s)   # InputError if unusable
    out = update_servo(servo, sample)                                     # ServoOutput

so a result in process equals the graph's: the same objects, the same order, the same dt rule.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from tactile_servo.core.config import param
from tactile_servo.core.errors import InputError

__all__ = ["FeatureInputConfig", "FeatureSample", "FeatureGate", "ServoOutput", "TiltServo", "update_servo",
           "FIRST_SAMPLE_PERIOD_S"]

# dt of the very first sample, before a second stamp exists: the skin's nominal scan period
FIRST_SAMPLE_PERIOD_S = 1.0 / 300.0


@dataclass
class FeatureInputConfig:
    max_gap_s: float = param(0.05, "a feature sample later than this after the previous one "
                             "interrupts the servo (history dropped, command kept): the skin, the "
                             "features or the link stopped meanwhile (0 = never)", unit="s",
                             low=0.0, high=60.0)


@dataclass(frozen=True)
class FeatureSample:
    """One admitted feature sample: what a tilt controller reads."""

    stamp_s: float
    in_contact: bool
    position_m: float  # c
    velocity_m_s: float  # c_dot
    dt_s: float  # since the last admitted sample (FIRST_SAMPLE_PERIOD_S for the first)
    after_gap: bool = False  # more than the gate's max_gap_s since the last admitted sample


class FeatureGate:
    """Admits feature samples in order: finite values and strictly increasing stamps.

    A rejected sample raises :class:`InputError` naming the field (message field names, so a
    node can report them as they are) and leaves the gate as it was. A sample more than
    ``max_gap_s`` after the last one (the sensor, the features or the link stopped for a
    while: 0 = never) is flagged ``after_gap``; :func:`update_servo` then interrupts the servo.
    """

    def __init__(self, max_gap_s: float = 0.0) -> None:
        self.max_gap_s = float(max_gap_s)
        self.last_stamp_s: float | None = None
        self.gaps = 0

    def reset(self) -> None:
        self.last_stamp_s = None

    def admit(self, stamp_s: float, in_contact: bool, position_m: float,
              velocity_m_s: float) -> FeatureSample:
        for name, value in (("pose.pose.position.x", position_m),
                            ("twist.twist.linear.x", velocity_m_s), ("header.stamp", stamp_s)):
            if not math.isfinite(value):
                raise InputError(name, f"is {value}, not finite")
        last = self.last_stamp_s
        if last is not None and stamp_s <= last:
            raise InputError("header.stamp", f"{stamp_s:.9f} s does not increase past "
                                             f"{last:.9f} s")
        dt = FIRST_SAMPLE_PERIOD_S if last is None else stamp_s - last
        gap = last is not None and 0.0 < self.max_gap_s < dt
        self.gaps += gap
        self.last_stamp_s = stamp_s
        return FeatureSample(stamp_s, bool(in_contact), position_m, velocity_m_s, dt, gap)


@dataclass(frozen=True)
class ServoOutput:
    """A servo's answer to one sample."""

    alpha: float  # the tilt command [rad], finite and within the servo's limits
    sampled: bool  # this sample was a control instant (else the command is held)
    step: Any = None  # the controller's own result at a control instant (e.g. a DdmpcStep)
    data_swapped: bool = False  # DDMPC online data: the window replaced the data here
    fallback: str = ""  # why this command is a fallback and not the law's answer ("": it is)


class TiltServo(ABC):
    """A tilt controller: feature samples in, forearm tilt out (``alpha`` is the last command)."""

    alpha: float

    @abstractmethod
    def update(self, sample: FeatureSample) -> ServoOutput:
        """The command answering ``sample``."""

    @abstractmethod
    def reset(self) -> None:
        """Back to the state right after construction (history, plans, counters)."""

    @abstractmethod
    def interrupt(self) -> None:
        """The input stream had a gap: forget what was measured before it (increments, past
        window, plans made from it) and start again from the last command, which stays."""


def update_servo(servo: TiltServo, sample: FeatureSample) -> ServoOutput:
    """What both drivers call per admitted sample: a sample after a gap first interrupts the
    servo (its history spans the gap, during which the arm did something else), then the
    servo answers it."""
    if sample.after_gap:
        servo.interrupt()
    return servo.update(sample)
