"""The two-axis baseline: paper 000's incremental PID once per axis, no ROS.

The forearm's pitch ``alpha`` answers the error along the skin, ``e_x = c - c_ref`` (as for the
bottle), its roll ``beta`` the error across, ``e_y = l - l_ref``: a positive roll lifts the
skin's +y edge and rolls the ball back towards -y, so both loops have the same sign. Each loop is
:class:`tactile_servo.core.bottle.pid.IncrementalPid` (velocity form, derivative on the tactile
velocity, output rate limit and saturation) with its own gains; a PRBS per axis can be added to
the commands for the DDMPC's data (persistently exciting on both inputs).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from tactile_servo.core.bottle.excitation import ExcitationConfig, excitation_signal
from tactile_servo.core.bottle.pid import IncrementalPid, PidConfig
from tactile_servo.core.bottle.servo import (FIRST_SAMPLE_PERIOD_S, FeatureSample, ServoOutput,
                                             TiltServo)
from tactile_servo.core.config import check_live_change, param

__all__ = ["AxisPidConfig", "BallPidConfig", "BallPidServo"]


@dataclass
class AxisPidConfig:
    kp: float = param(3.0, "proportional gain", unit="rad/m", low=0.0, high=1000.0, live=True)
    ki: float = param(0.0, "integral gain", unit="rad/(m s)", low=0.0, high=10000.0, live=True)
    kd: float = param(1.0, "derivative gain on the tactile velocity", unit="rad s/m", low=0.0,
                      high=1000.0, live=True)
    limit_rad: float = param(0.25, "output saturation", unit="rad", low=0.0, high=1.5,
                             live=True)
    rate_limit_rad_s: float = param(2.0, "output rate limit", unit="rad/s", low=0.0,
                                    high=100.0, live=True)
    rest_rad: float = param(0.0, "command without contact", unit="rad", low=-1.5, high=1.5)


@dataclass
class BallPidConfig:
    reference_m: float = param(0.13, "set point along the forearm (skin x)", unit="m", low=0.0,
                               high=1.0, live=True)
    reference_lateral_m: float = param(0.0, "set point across the forearm (skin y)", unit="m",
                                       low=-0.1, high=0.1, live=True)
    sample_every: int = param(1, "control every k-th feature sample, holding the commands in "
                              "between", low=1, high=100, integer=True)
    along: AxisPidConfig = field(default_factory=AxisPidConfig)  # pitch from the error along
    across: AxisPidConfig = field(default_factory=AxisPidConfig)  # roll from the error across
    # an excitation added to each command: the two-input DDMPC's data collection
    excitation_along: ExcitationConfig = field(default_factory=ExcitationConfig)
    excitation_across: ExcitationConfig = field(default_factory=lambda: ExcitationConfig(seed=1))


def _axis(reference_m: float, axis: AxisPidConfig) -> PidConfig:
    return PidConfig(reference_m=reference_m, kp=axis.kp, ki=axis.ki, kd=axis.kd,
                     alpha_limit_rad=axis.limit_rad, alpha_rate_limit_rad_s=axis.rate_limit_rad_s,
                     alpha_rest_rad=axis.rest_rad)


class BallPidServo(TiltServo):
    """One incremental PID per axis at the same control instants; ``alpha`` and ``roll`` are the
    last commands. The PIDs never see the excitation (it is added after them)."""

    def __init__(self, config: BallPidConfig):
        self.config = config
        self.pitch = IncrementalPid(_axis(config.reference_m, config.along))
        self.roll_pid = IncrementalPid(_axis(config.reference_lateral_m, config.across))
        self.reset()

    def reset(self) -> None:
        self.pitch.reset()
        self.roll_pid.reset()
        self.excitations = (excitation_signal(self.config.excitation_along),
                            excitation_signal(self.config.excitation_across))
        self.alpha, self.roll = self.pitch.alpha, self.roll_pid.alpha
        self._count = 0
        self._last_sample_s: float | None = None
        self._first_s: float | None = None

    def retune(self, config: BallPidConfig) -> None:
        """New gains, set points or limits (the live parameters), from the next control instant
        on; ConfigError if a structural one differs."""
        self.config = check_live_change(self.config, config)
        self.pitch.config = _axis(config.reference_m, config.along)
        self.roll_pid.config = _axis(config.reference_lateral_m, config.across)

    def interrupt(self) -> None:
        self.pitch.restart_increments()
        self.roll_pid.restart_increments()
        self._last_sample_s = None

    def update(self, sample: FeatureSample) -> ServoOutput:
        cfg = self.config
        sampled = self._count % cfg.sample_every == 0
        self._count += 1
        if not sampled:
            return ServoOutput(self.alpha, False, roll=self.roll)
        f = sample.features
        if self._first_s is None:
            self._first_s = f.stamp_s
        dt = (cfg.sample_every * FIRST_SAMPLE_PERIOD_S if self._last_sample_s is None
              else f.stamp_s - self._last_sample_s)
        self._last_sample_s = f.stamp_s
        pitch = self.pitch.step(f.in_contact, f.position_m, f.velocity_m_s, dt)
        roll = self.roll_pid.step(f.in_contact, f.lateral_m, f.lateral_velocity_m_s, dt)
        t = f.stamp_s - self._first_s
        along, across = self.excitations
        if f.in_contact:
            pitch += along.value(t)
            roll += across.value(t)
        lim_a, lim_r = cfg.along.limit_rad, cfg.across.limit_rad
        self.alpha = min(max(pitch, -lim_a), lim_a)
        self.roll = min(max(roll, -lim_r), lim_r)
        return ServoOutput(self.alpha, True, roll=self.roll)
