"""What every tilt controller of the bottle shares: the gate that admits feature samples, the
interface the PID and the DDMPC implement, and the controller node's rules. No ROS.

A controller node and the in-process driver both call, per feature record::

    answer = controller.answer(features)   # TiltController: gate, gap rule, servo, rate

and publish ``answer.alpha``: a result in process equals the graph's, with the same objects,
the same order and the same dt rule.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from tactile_servo.core.bottle.features import TactileFeatures
from tactile_servo.core.config import param
from tactile_servo.core.errors import InputError, Rejection

__all__ = ["FeatureInputConfig", "FeatureSample", "FeatureGate", "ServoOutput", "TiltServo",
           "update_servo", "TiltController", "TiltAnswer", "FIRST_SAMPLE_PERIOD_S",
           "LAST_COMMAND_REPEATED", "PAUSED_MESSAGE"]

# dt of the very first sample, before a second stamp exists: the skin's nominal scan period
FIRST_SAMPLE_PERIOD_S = 1.0 / 300.0
LAST_COMMAND_REPEATED = "last command repeated"  # the answer to a rejected feature sample
PAUSED_MESSAGE = "paused: last command held"


@dataclass
class FeatureInputConfig:
    max_gap_s: float = param(0.05, "a feature sample later than this after the previous one "
                             "interrupts the servo (history dropped, command kept): the skin, the "
                             "features or the link stopped meanwhile (0 = never)", unit="s",
                             low=0.0, high=60.0)


@dataclass(frozen=True)
class FeatureSample:
    """An admitted feature record with its timing: what a tilt controller reads."""

    features: TactileFeatures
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

    def admit(self, features: TactileFeatures) -> FeatureSample:
        stamp_s = features.stamp_s
        for name, value in (("pose.pose.position.x", features.position_m),
                            ("pose.pose.position.y", features.lateral_m),
                            ("twist.twist.linear.x", features.velocity_m_s),
                            ("twist.twist.linear.y", features.lateral_velocity_m_s),
                            ("header.stamp", stamp_s)):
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
        return FeatureSample(features, dt, gap)


@dataclass(frozen=True)
class ServoOutput:
    """A servo's answer to one sample."""

    alpha: float  # the tilt command [rad], finite and within the servo's limits
    sampled: bool  # this sample was a control instant (else the command is held)
    step: Any = None  # the controller's own result at a control instant (e.g. a DdmpcStep)
    data_swaps: int = 0  # DDMPC online data: how often the window has replaced the data
    fallback: str = ""  # why this command is a fallback and not the law's answer ("": it is)
    roll: float | None = None  # a two-axis servo's roll command [rad] (None: one axis)


class TiltServo(ABC):
    """A tilt controller: feature samples in, forearm tilt out (``alpha`` is the last command;
    a two-axis servo also commands the forearm's ``roll``, None for one axis)."""

    alpha: float
    roll: float | None = None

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

    def status_values(self, out: ServoOutput) -> dict | None:
        """The controller's own status at this output (key-values as its status topic carries
        them), or None: none to report (the default)."""
        return None


def update_servo(servo: TiltServo, sample: FeatureSample) -> ServoOutput:
    """A sample after a gap first interrupts the servo (its history spans the gap, during which
    the arm did something else), then the servo answers it."""
    if sample.after_gap:
        servo.interrupt()
    return servo.update(sample)


@dataclass(frozen=True)
class TiltAnswer:
    """A tilt controller's answer to one feature record: the command to publish and, unless the
    record was rejected, the admitted sample and the servo's output."""

    alpha: float  # [rad]
    rate_rad_s: float  # its change since the previous command per sample period (0: repeated)
    sample: FeatureSample | None = None
    output: ServoOutput | None = None
    status: dict | None = None  # the servo's own status here, typed (TiltServo.status_values)
    rejected: Rejection | None = None
    paused: bool = False  # the controller is paused: the last command, held
    roll: float | None = None  # a two-axis servo's roll command [rad] (None: one axis)
    roll_rate_rad_s: float = 0.0

    def state(self) -> tuple[bool, str]:
        """(degraded, message): the controller node's state after this answer."""
        if self.paused:
            return True, PAUSED_MESSAGE
        if self.rejected is not None:
            return True, f"rejected input ({self.rejected.field}): {LAST_COMMAND_REPEATED}"
        if self.sample.after_gap:
            return True, "input gap: history dropped, resumed from the last command"
        if not self.sample.features.in_contact:
            return True, "no contact: tilt returning to rest at the rate limit"
        if self.output.fallback:
            return True, f"fallback: {self.output.fallback}"
        return False, "servoing"


class TiltController:
    """The rules of a tilt controller node, for any :class:`TiltServo`: a feature record goes
    through the :class:`FeatureGate`; a rejected one (NaN/inf values, a stamp that does not
    increase) is answered with the last command again, so the lockstep simulator always gets
    its answer and the IK never sees NaN; an admitted one goes to the servo (after a gap,
    interrupted first, :func:`update_servo`)."""

    def __init__(self, servo: TiltServo, gate: FeatureGate):
        self.servo = servo
        self.gate = gate
        self.fallbacks = 0
        self.paused = False
        self.resets = 0

    def pause(self, paused: bool) -> str:
        """Pause (the last command is held, the servo sees no sample) or resume: on resume the
        servo starts again from the held command, as after an input gap (the gate forgets the
        last stamp, the servo its history). Returns what happened."""
        if paused == self.paused:
            return "already paused" if paused else "not paused"
        self.paused = paused
        if not paused:
            self.gate.reset()
            self.servo.interrupt()
        return "paused: last command held" if paused else "resumed from the held command"

    def reset(self) -> str:
        """The servo back to its start (tilt at rest, history, plans), the gate too; a pause
        stays as it is."""
        self.servo.reset()
        self.gate.reset()
        self.resets += 1
        return f"reset: tilt {self.servo.alpha:g} rad, history cleared"

    def answer(self, features: TactileFeatures) -> TiltAnswer:
        previous, previous_roll = self.servo.alpha, self.servo.roll
        if self.paused:
            return TiltAnswer(previous, 0.0, paused=True, roll=previous_roll)
        try:
            sample = self.gate.admit(features)
        except InputError as exc:
            return TiltAnswer(previous, 0.0, rejected=Rejection(exc, LAST_COMMAND_REPEATED),
                              roll=previous_roll)
        out = update_servo(self.servo, sample)
        self.fallbacks += bool(out.fallback)
        roll_rate = 0.0 if out.roll is None else (out.roll - previous_roll) / sample.dt_s
        return TiltAnswer(out.alpha, (out.alpha - previous) / sample.dt_s, sample, out,
                          self.servo.status_values(out), roll=out.roll,
                          roll_rate_rad_s=roll_rate)

    def counters(self) -> dict[str, float]:
        """What the node reports on /diagnostics besides its message counts."""
        values = {"input_gaps": self.gate.gaps, "fallbacks": self.fallbacks,
                  "alpha_rad": float(self.servo.alpha), "paused": self.paused,
                  "resets": self.resets}
        if self.servo.roll is not None:
            values["roll_rad"] = float(self.servo.roll)
        return values
