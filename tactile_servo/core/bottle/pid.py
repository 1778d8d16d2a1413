"""Incremental PID on the contact position: the baseline of paper 000 (section IV), no ROS.

Error ``e = c - c_ref`` (positive: the bottle is towards the wrist of where it should be), output
the forearm tilt ``alpha`` (positive: wrist end up, which rolls the bottle back towards the
elbow). The incremental (velocity) form updates the command by

.. math:: \\Delta\\alpha_k = K_p (e_k - e_{k-1}) + K_i\\,T\\,e_k + K_d (\\dot e_k - \\dot e_{k-1})

with ``e_dot`` the measured tactile velocity (``derivative_input: velocity``: the features'
``c_dot``, eq. 2 through their filter, the paper's FIR) or the first difference of the position it
is given (``position``: ``(e_k - e_{k-1}) / T``, unfiltered); the paper's "high gain on the
derivative term" acts on it. Then the output saturates,
``alpha_k = clip(alpha_{k-1} + clip(Delta, +-r T), +-alpha_max)``.
Saturating the accumulated output is the incremental form's anti-windup. Without contact the
command decays to ``alpha_rest`` at the rate limit, and the increments restart on the next contact.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from tactile_servo.core.bottle.excitation import ExcitationConfig, excitation_signal
from tactile_servo.core.bottle.servo import (FIRST_SAMPLE_PERIOD_S, FeatureSample, ServoOutput,
                                             TiltServo)
from tactile_servo.core.config import check_live_change, param

__all__ = ["PidConfig", "IncrementalPid", "PidServoConfig", "PidServo"]


@dataclass
class PidConfig:
    reference_m: float = param(0.13, "desired contact position c_ref along the forearm",
                               unit="m", low=0.0, high=1.0, live=True)
    kp: float = param(3.0, "proportional gain", unit="rad/m", low=0.0, high=1000.0, live=True)
    ki: float = param(0.0, "integral gain", unit="rad/(m s)", low=0.0, high=10000.0, live=True)
    kd: float = param(1.0, "derivative gain on the tactile velocity", unit="rad s/m", low=0.0,
                      high=1000.0, live=True)
    alpha_limit_rad: float = param(0.25, "output saturation |alpha|", unit="rad", low=0.0,
                                   high=1.5, live=True)
    alpha_rate_limit_rad_s: float = param(2.0, "output rate limit", unit="rad/s", low=0.0,
                                          high=100.0, live=True)
    alpha_rest_rad: float = param(0.0, "command without contact", unit="rad", low=-1.5,
                                  high=1.5)
    derivative_input: str = param(
        "velocity", "what the derivative acts on: velocity (the features' tactile velocity, "
        "through their filter) or position (the first difference of the position, unfiltered)",
        choices=("velocity", "position"))


class IncrementalPid:
    """The incremental PID above; call :meth:`step` once per feature sample."""

    def __init__(self, config: PidConfig, alpha0_rad: float | None = None):
        self.config = config
        self._alpha0 = None if alpha0_rad is None else float(alpha0_rad)
        self.reset()

    def reset(self) -> None:
        """Back to the start: at ``alpha0_rad`` if given, else at rest (``alpha_rest_rad``)."""
        self.alpha = self.config.alpha_rest_rad if self._alpha0 is None else self._alpha0
        self._prev: tuple[float, float] | None = None  # (e, e_dot) of the last step

    def restart_increments(self) -> None:
        """The next step is a first sample (no previous error to take increments from)."""
        self._prev = None

    def step(self, in_contact: bool, position_m: float, velocity_m_s: float, dt_s: float) -> float:
        """The new tilt command [rad], finite and within the limits whatever the input."""
        cfg = self.config
        max_step = cfg.alpha_rate_limit_rad_s * max(dt_s, 0.0)
        if not (in_contact and math.isfinite(position_m) and math.isfinite(velocity_m_s)
                and dt_s > 0.0):
            self._prev = None
            delta = cfg.alpha_rest_rad - self.alpha
        else:
            e = position_m - cfg.reference_m
            if cfg.derivative_input == "velocity":
                e_dot = velocity_m_s
            else:  # the first difference; none on a contact's first sample
                e_dot = 0.0 if self._prev is None else (e - self._prev[0]) / dt_s
            if self._prev is None:
                self._prev = (e, e_dot)
                # first sample of a contact: no history for the increments; act on P and D once
                delta = cfg.kp * e + cfg.kd * e_dot - (self.alpha - cfg.alpha_rest_rad)
            else:
                e0, e_dot0 = self._prev
                delta = cfg.kp * (e - e0) + cfg.ki * dt_s * e + cfg.kd * (e_dot - e_dot0)
                self._prev = (e, e_dot)
        delta = min(max(delta, -max_step), max_step)
        self.alpha = min(max(self.alpha + delta, -cfg.alpha_limit_rad), cfg.alpha_limit_rad)
        return self.alpha


@dataclass
class PidServoConfig:
    sample_every: int = param(1, "control every k-th feature sample, holding the command in "
                              "between (2: 150 Hz, the DDMPC's rate, for data collection)",
                              low=1, high=100, integer=True)
    # data collection that shows the plant rather than the PID: its feedback off for a while
    open_loop_start_s: float = param(0.0, "start of the open-loop window, time since the "
                                     "first sample", unit="s", low=0.0, high=1e6)
    open_loop_duration_s: float = param(
        0.0, "length of the open-loop window: the command is alpha_rest plus the excitation, "
        "the PID's feedback off (0: no window)", unit="s", low=0.0, high=1e6)
    open_loop_abort_m: float = param(0.05, "the window ends early once |c - c_ref| exceeds "
                                     "this (the PID catches the body)", unit="m", low=1e-4,
                                     high=1.0)


class PidServo(TiltServo):
    """The PID at a (possibly reduced) control rate with an optional excitation added to its
    output: what the ``pid_controller`` node and the in-process loop run. The PID's own state
    never sees the excitation (it is added after), so the baseline's behaviour is unchanged
    when it is off. In the open-loop window (``PidServoConfig.open_loop_*``) the command is
    ``alpha_rest`` plus the excitation alone; after it the PID restarts from ``alpha_rest``
    (its first-sample rule), the excitation still added."""

    def __init__(self, pid: PidConfig, servo: PidServoConfig,
                 excitation: ExcitationConfig | None = None):
        self.pid = IncrementalPid(pid)
        self.config = servo
        self._excitation_config = excitation or ExcitationConfig()
        self.reset()

    def reset(self) -> None:
        self.pid.reset()
        self.excitation = excitation_signal(self._excitation_config)
        self.alpha = self.pid.alpha
        self._count = 0
        self._last_sample_s: float | None = None
        self._first_s: float | None = None
        self._open_loop_over = False  # the window has ended (or was cut short)

    def retune(self, pid: PidConfig) -> None:
        """New gains, reference or limits (the live parameters of :class:`PidConfig`), used
        from the next control instant on; ConfigError if a structural one differs."""
        self.pid.config = check_live_change(self.pid.config, pid)

    def interrupt(self) -> None:
        """After a gap: the increments start afresh (the first-sample rule), the command stays."""
        self.pid.restart_increments()
        self._last_sample_s = None

    def update(self, sample: FeatureSample) -> ServoOutput:
        """The command for a feature sample; the PID's dt is the time since its last control
        instant (``sample_every`` nominal periods for the first)."""
        sampled = self._count % self.config.sample_every == 0
        self._count += 1
        if not sampled:
            return ServoOutput(self.alpha, False)
        f = sample.features
        stamp_s = f.stamp_s
        if self._first_s is None:
            self._first_s = stamp_s
        dt = (self.config.sample_every * FIRST_SAMPLE_PERIOD_S if self._last_sample_s is None
              else stamp_s - self._last_sample_s)
        self._last_sample_s = stamp_s
        t = stamp_s - self._first_s
        lim = self.pid.config.alpha_limit_rad
        extra = self.excitation.value(t) if f.in_contact else 0.0
        if self._open_loop(t, f):
            # the PID's own command rests (the excitation is added after it, as always); it
            # restarts from there with the first-sample rule once the window is over
            self.pid.restart_increments()
            self.pid.alpha = self.pid.config.alpha_rest_rad
            self.alpha = min(max(self.pid.alpha + extra, -lim), lim)
            return ServoOutput(self.alpha, True)
        base = self.pid.step(f.in_contact, f.position_m, f.velocity_m_s, dt)
        self.alpha = min(max(base + extra, -lim), lim)
        return ServoOutput(self.alpha, True)

    def _open_loop(self, t_s: float, features) -> bool:
        """Whether the command is open loop at ``t_s``: inside the window, in contact, and the
        body within ``open_loop_abort_m`` of the reference ever since the window began."""
        cfg = self.config
        start = cfg.open_loop_start_s
        if self._open_loop_over or not start <= t_s < start + cfg.open_loop_duration_s:
            return False
        error = features.position_m - self.pid.config.reference_m
        if not features.in_contact or abs(error) > cfg.open_loop_abort_m:
            self._open_loop_over = True
            return False
        return True
