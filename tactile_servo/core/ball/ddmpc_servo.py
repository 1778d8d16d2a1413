"""The two-input DDMPC as a tactile servo for the ball: features in, pitch and roll out. No ROS.

Paper 000's controller (eq. 5-10, Algorithm 1) with ``m = 2`` inputs, ``u = (alpha, beta)``
(the forearm's pitch and roll), and ``p = 4`` outputs,
``y = (c - c_ref, c_dot, l - l_ref, l_dot)`` (the contact along and across the skin and their
velocities, eq. 1-3 in two coordinates), equilibrium ``(u^s, y^s) = ((alpha_rest, beta_rest),
0)``. The QP is :class:`tactile_servo.core.bottle.ddmpc.Ddmpc`'s, with its box and rate limits on
both inputs. Around it, the bottle servo's rules
(:class:`tactile_servo.core.bottle.ddmpc_servo.DdmpcServo`) in their paper form: the last ``n``
(input, output) pairs are the initial condition (8); a lost contact clears them and both angles
return to rest at the rate limit until ``n`` new samples are in; a gap interrupts the same way
with the command held.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from tactile_servo.core.bottle.ddmpc import Dataset, DatasetError, Ddmpc, DdmpcConfig
from tactile_servo.core.bottle.ddmpc_servo import check_control_rate, step_status
from tactile_servo.core.bottle.servo import FeatureSample, ServoOutput, TiltServo
from tactile_servo.core.config import check_live_change, param

__all__ = ["BallDdmpcServoConfig", "BallDdmpcServo", "INPUTS", "OUTPUTS"]

INPUTS = 2  # pitch, roll
OUTPUTS = 4  # position and velocity along, position and velocity across


@dataclass
class BallDdmpcServoConfig:
    reference_m: float = param(0.13, "set point along the forearm (skin x)", unit="m", low=0.0,
                               high=1.0, live=True)
    reference_lateral_m: float = param(0.0, "set point across the forearm (skin y)", unit="m",
                                       low=-0.1, high=0.1, live=True)
    sample_every: int = param(1, "control every k-th feature sample; the dataset must be "
                              "sampled at the same rate", low=1, high=100, integer=True)
    order: int = param(0, "system order n, the past window's length (eq. 6); 0: the "
                          "dataset's", low=0, high=50, integer=True)
    position_scale_m: float = param(0.005, "normalisation of both position outputs in the QP",
                                    unit="m", low=1e-6, high=1.0)
    velocity_scale_m_s: float = param(0.03, "normalisation of both velocity outputs in the QP",
                                      unit="m/s", low=1e-6, high=10.0)
    alpha_rest_rad: float = param(0.0, "equilibrium pitch, also the command without contact",
                                  unit="rad", low=-1.5, high=1.5)
    roll_rest_rad: float = param(0.0, "equilibrium roll, also the command without contact",
                                 unit="rad", low=-1.5, high=1.5)
    ddmpc: DdmpcConfig = field(default_factory=DdmpcConfig)


class BallDdmpcServo(TiltServo):
    """Call :meth:`update` once per feature sample; ``step`` of its output is the
    :class:`~tactile_servo.core.bottle.ddmpc.DdmpcStep` at control instants with a full history."""

    def __init__(self, dataset: Dataset, config: BallDdmpcServoConfig):
        if config.order:
            dataset = replace(dataset, order=config.order)
        m, p = dataset.u.shape[1], dataset.y.shape[1]
        if (m, p) != (INPUTS, OUTPUTS):
            raise DatasetError(f"the ball's DDMPC needs data with {INPUTS} inputs (pitch, roll) "
                               f"and {OUTPUTS} outputs, the dataset has {m} and {p}")
        self.config = config
        self.u_s = np.array([config.alpha_rest_rad, config.roll_rest_rad])
        scale = [config.position_scale_m, config.velocity_scale_m_s]
        self.mpc = Ddmpc(dataset, config.ddmpc, self.u_s, np.zeros(OUTPUTS), scale * 2)
        self.n = self.mpc.n
        self.reset()

    @property
    def rate_hz(self) -> float:
        return self.mpc.dataset.rate_hz

    def reset(self) -> None:
        self.mpc.reset()
        self._history: deque = deque(maxlen=self.n)  # (u applied before, y measured)
        self._count = 0
        self.alpha, self.roll = float(self.u_s[0]), float(self.u_s[1])
        self._rate_checked = False

    def retune(self, config: BallDdmpcServoConfig) -> None:
        """New set points (the live parameters), from the next control instant on."""
        self.config = check_live_change(self.config, config)

    def interrupt(self) -> None:
        self._history.clear()
        self.mpc.clear_plan()
        self.mpc.set_last_input(self._applied())

    def _applied(self) -> np.ndarray:
        return np.array([self.alpha, self.roll])

    def update(self, sample: FeatureSample) -> ServoOutput:
        cfg = self.config
        if not self._rate_checked and self._count and not sample.after_gap and sample.dt_s > 0:
            self._check_rate(sample.dt_s)
        sampled = self._count % cfg.sample_every == 0
        self._count += 1
        if not sampled:
            return ServoOutput(self.alpha, False, roll=self.roll)
        f = sample.features
        y = np.array([f.position_m - cfg.reference_m, f.velocity_m_s,
                      f.lateral_m - cfg.reference_lateral_m, f.lateral_velocity_m_s])
        if not (f.in_contact and np.all(np.isfinite(y))):
            # towards rest at the rate limit; the initial condition is gone, as after a gap
            du = cfg.ddmpc.du_max_rad
            u = self._applied()
            self._hold(u + np.clip(self.u_s - u, -du, du))
            self.interrupt()
            return ServoOutput(self.alpha, True, roll=self.roll)
        self._history.append((self._applied(), y))
        if len(self._history) < self.n:
            return ServoOutput(self.alpha, True, roll=self.roll)
        u_past = np.array([h[0] for h in self._history])
        y_past = np.array([h[1] for h in self._history])
        step = self.mpc.step(u_past, y_past)
        self._hold(step.u)
        return ServoOutput(self.alpha, True, step, fallback="" if step.ok else step.status.value,
                           roll=self.roll)

    def status_values(self, out: ServoOutput) -> dict | None:
        """The status of a control instant with a QP step, as ``controller/ddmpc_status``
        carries it (``alpha_rad`` is the pitch; the roll goes out with the tilt command)."""
        return None if out.step is None else step_status(out.step, out.alpha)

    def _hold(self, u: np.ndarray) -> None:
        self.alpha, self.roll = float(u[0]), float(u[1])

    def _check_rate(self, feature_period_s: float) -> None:
        self._rate_checked = True
        check_control_rate(feature_period_s, self.config.sample_every, self.mpc.dataset.rate_hz)
