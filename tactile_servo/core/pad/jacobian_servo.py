"""The tactile servo of paper 001: follow a demonstrated sequence of pressure images. No ROS.

Per pressure image (the pad's frame, flattened to ``p``, n tactels):

1. **Step switching** (:class:`StepSequencer`): the desired image is the demonstration's current
   step; when the normalised cross-correlation of the observed image with it reaches
   ``ncc_threshold`` (0.9, the paper's), the next step becomes the desired one, until every
   step is matched. A step not matched within ``step_timeout_s`` ends the run as a failure
   naming the step (never a hang).
2. **Jacobian update** (eq. 11-12,
   :class:`tactile_servo.core.pad.tactile_jacobian.JacobianEstimator`) from the image change
   since the last image and the pose increment the servo commanded in between (its own command:
   it never sees the robot's state). Off for the conventional
   fixed-Jacobian baseline (``update_jacobian: false``).
3. **PI law** (eq. 4): ``u = K J^+ (e + (1/T_i) int e dt)``, ``e = p_des - p_cur``, with the
   damped pseudo-inverse of the estimate, the integral frozen while the command saturates
   (anti-windup), each DoF's velocity clipped to its limit. ``u`` is a pad velocity (y, z in m/s,
   roll in rad/s); the IK turns the pose it integrates to joint commands.

Without contact (total pressure below ``contact_min``) the servo backs off: it commands
``back_off_speed_m_s`` away from the object (+z: the z stage's positive direction lifts the pad)
and holds y and roll, the integral is cleared, and the step's time limit keeps running (a
contact that does not come back ends the run as a failure). A non-finite image or an unusable estimate stops the pad (zero velocity) with the
cause in the status.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tactile_servo.core.config import ConfigError, check_live_change, param
from tactile_servo.core.errors import InputError
from tactile_servo.core.pad.ncc import normalized_cross_correlation
from tactile_servo.core.pad.tactile_jacobian import (JacobianEstimator, JacobianEstimatorConfig,
                                                     JacobianUpdate, damped_pseudo_inverse)

__all__ = ["DemonstrationError", "Demonstration", "SequencerConfig", "StepSequencer",
           "PiConfig", "JacobianServoConfig", "ServoStatus", "PadServoOutput", "JacobianServo"]

DOF = ("y", "z", "roll")


class DemonstrationError(InputError):
    """A demonstration file cannot be used; ``field`` names what is wrong."""


@dataclass
class Demonstration:
    """The taught sequence: one desired pressure image per step (rows x cols, the pad's unit),
    the rate they were taken at, where they came from, and the taught pad poses (y, z, roll), kept
    for evaluation only (the servo never reads them)."""

    images: np.ndarray  # (steps, rows, cols) float32
    rate_hz: float
    source: str
    taught_poses: np.ndarray  # (steps, 3)

    def __post_init__(self):
        self.images = np.asarray(self.images, dtype=np.float32)
        self.taught_poses = np.asarray(self.taught_poses, dtype=float)
        if self.images.ndim != 3 or self.images.shape[0] == 0:
            raise DemonstrationError("images", f"a non-empty (steps, rows, cols) array, got "
                                               f"shape {self.images.shape}")
        if not np.all(np.isfinite(self.images)):
            raise DemonstrationError("images", "non-finite values")
        if self.taught_poses.shape != (self.images.shape[0], len(DOF)):
            raise DemonstrationError("taught_poses", f"shape ({self.images.shape[0]}, "
                                                     f"{len(DOF)}) expected, got "
                                                     f"{self.taught_poses.shape}")
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise DemonstrationError("rate_hz", f"{self.rate_hz} is not a positive rate")

    @property
    def steps(self) -> int:
        return self.images.shape[0]

    @property
    def shape(self) -> tuple[int, int]:
        return self.images.shape[1], self.images.shape[2]

    def save(self, path: str | Path) -> None:
        np.savez_compressed(path, images=self.images, rate_hz=self.rate_hz, source=self.source,
                            taught_poses=self.taught_poses)

    @classmethod
    def load(cls, path: str | Path, shape: tuple[int, int] | None = None) -> "Demonstration":
        """Read a demonstration; ``shape`` (the pad's rows, cols) must match if given."""
        try:
            with np.load(path, allow_pickle=False) as f:
                demo = cls(f["images"], float(f["rate_hz"]), str(f["source"]),
                           f["taught_poses"])
        except (OSError, KeyError, ValueError) as exc:
            raise DemonstrationError("file", f"cannot read demonstration {path}: {exc}") from exc
        if shape is not None and demo.shape != tuple(shape):
            raise DemonstrationError("images", f"{demo.shape[0]} x {demo.shape[1]} images, "
                                               f"the pad is {shape[0]} x {shape[1]}")
        return demo


@dataclass
class SequencerConfig:
    ncc_threshold: float = param(0.9, "the desired image advances when the normalised cross-"
                                 "correlation with the observed one reaches this", low=-1.0,
                                 high=1.0)
    step_timeout_s: float = param(5.0, "a step not matched within this ends the run as a "
                                  "failure", unit="s", low=0.0, high=3600.0)
    lookback_steps: int = param(0, "beyond the paper (0 = its rule alone): a step also needs "
                                "the observed image to correlate at least as well with it as "
                                "with the step this many steps back, so that the desired step "
                                "cannot run ahead of a pad that has stopped", low=0,
                                high=100000, integer=True)


class StepSequencer:
    """Which demonstrated step is desired now; call :meth:`observe` once per image."""

    def __init__(self, demonstration: Demonstration, config: SequencerConfig):
        self.demo = demonstration
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.index = 0
        self.step_started_s: float | None = None
        self.ncc_at_switch: list[float] = []
        self.failed_step: int | None = None
        self.last_ncc = math.nan

    @property
    def done(self) -> bool:
        return self.index >= self.demo.steps

    @property
    def desired(self) -> np.ndarray:
        return self.demo.images[min(self.index, self.demo.steps - 1)]

    def observe(self, stamp_s: float, image: np.ndarray) -> float:
        """The NCC of ``image`` with the desired step; advances on a match, records a failure
        on a time-out (the index then stays on the failed step)."""
        if self.done or self.failed_step is not None:
            return self.last_ncc
        if self.step_started_s is None:
            self.step_started_s = stamp_s
        ncc = normalized_cross_correlation(self.desired, image)
        self.last_ncc = ncc
        back = self.config.lookback_steps
        if ncc >= self.config.ncc_threshold and (back == 0 or self.index < back or ncc >= \
                normalized_cross_correlation(self.demo.images[self.index - back], image)):
            self.ncc_at_switch.append(ncc)
            self.index += 1
            self.step_started_s = stamp_s
        else:
            self.timed_out(stamp_s)
        return ncc

    def timed_out(self, stamp_s: float) -> bool:
        """Whether the current step has waited longer than ``step_timeout_s`` at ``stamp_s``
        (recorded as the failed step), also for frames that are not compared (no contact)."""
        if self.failed_step is None and not self.done:
            if self.step_started_s is None:
                self.step_started_s = stamp_s
            if stamp_s - self.step_started_s > self.config.step_timeout_s:
                self.failed_step = self.index
        return self.failed_step is not None


@dataclass
class PiConfig:
    # the measured defaults (docs/jacobian_servo.md): with K = 3 / s the pad lagged the
    # advancing desired step by v / K = 3 mm, beyond the image error's capture range
    gain: list[float] = param([100.0, 100.0, 10.0], "K of eq. (4), per DoF (y, z, roll) [1/s]",
                              low=0.0, high=1e6, live=True)
    integral_time_s: float = param(0.2, "T_i of eq. (4) (0 = no integral: the pad then lags a "
                                   "moving desired step and loses it)", unit="s", low=0.0,
                                   high=1e6, live=True)
    damping: float = param(1.0e-3, "damping of the pseudo-inverse (J^T J + d^2 I)^-1 J^T",
                           low=0.0, high=1e6)
    max_velocity: list[float] = param([0.05, 0.01, 0.05], "velocity limits (y, z in m/s, roll in "
                                      "rad/s)", low=0.0, high=10.0, live=True)

    def check(self):
        for name in ("gain", "max_velocity"):
            if len(getattr(self, name)) != len(DOF):
                raise ConfigError(name, getattr(self, name), f"{len(DOF)} values (y, z, roll)")


@dataclass
class JacobianServoConfig:
    update_jacobian: bool = param(True, "update the Jacobian online (eq. 11-12); false: the "
                                  "conventional fixed Jacobian (the baseline)")
    contact_min: float = param(5.0, "total pressure below which the pad is not in contact "
                               "(the pad's unit, summed over tactels)", low=0.0)
    back_off_speed_m_s: float = param(0.002, "speed away from the object without contact",
                                      unit="m/s", low=0.0, high=1.0)
    pi: PiConfig = field(default_factory=PiConfig)
    sequencer: SequencerConfig = field(default_factory=SequencerConfig)
    estimator: JacobianEstimatorConfig = field(default_factory=JacobianEstimatorConfig)


class ServoStatus(enum.Enum):
    FOLLOWING = "FOLLOWING"
    COMPLETE = "COMPLETE"  # every step matched: the pad stops
    FAILED = "FAILED"  # a step timed out: the pad stops
    NO_CONTACT = "NO_CONTACT"  # backing off
    BAD_INPUT = "BAD_INPUT"  # a non-finite image: the pad stops
    BAD_JACOBIAN = "BAD_JACOBIAN"  # the estimate cannot be inverted: the pad stops


@dataclass(frozen=True)
class PadServoOutput:
    velocity: np.ndarray  # (3,) y, z [m/s], roll [rad/s], finite and within the limits
    status: ServoStatus
    step: int  # index of the desired step
    ncc: float
    condition: float  # of the Jacobian estimate
    update: JacobianUpdate | None
    message: str = ""

    def status_values(self, steps_total: int) -> dict[str, str]:
        """This output as ``controller/jacobian_status`` carries it (one writer: the node
        publishes it, the in-process driver records it)."""
        u = self.update
        return {"status": self.status.value, "step": str(self.step),
                "steps_total": str(steps_total), "ncc": f"{self.ncc:.6f}",
                "condition": f"{self.condition:.6g}",
                "update": u.status.value if u is not None else "NONE",
                "update_norm": f"{u.change_norm:.6g}" if u is not None else "0",
                "velocity": ",".join(f"{v:.9g}" for v in self.velocity),
                "message": self.message}


class JacobianServo:
    """Images in, pad velocities out; call :meth:`update` once per pressure image."""

    def __init__(self, J0: np.ndarray, demonstration: Demonstration,
                 config: JacobianServoConfig):
        self.config = config
        self.estimator = JacobianEstimator(J0, config.estimator)
        n = self.estimator.shape[0]
        if demonstration.images[0].size != n:
            raise DemonstrationError("images", f"{demonstration.images[0].size} tactels per "
                                               f"image, the Jacobian has {n} rows")
        self.sequencer = StepSequencer(demonstration, config.sequencer)
        self._use_pi(config.pi)
        self.reset()

    def _use_pi(self, pi: PiConfig) -> None:
        self.gain = np.asarray(pi.gain, dtype=float)
        self.v_max = np.asarray(pi.max_velocity, dtype=float)

    def retune(self, config: JacobianServoConfig) -> None:
        """New PI gains, integral time or velocity limits (the live parameters of
        :class:`PiConfig`), used from the next image on; ConfigError if a structural one
        differs."""
        self.config = check_live_change(self.config, config)
        self._use_pi(config.pi)

    def reset(self) -> None:
        self.estimator.reset()
        self.sequencer.reset()
        self._integral = np.zeros(self.estimator.shape[0])
        self._last: tuple[float, np.ndarray] | None = None  # (stamp, image) of the last update
        self.velocity = np.zeros(len(DOF))  # commanded since the last image

    def _stop(self, status: ServoStatus, ncc: float, message: str,
              update: JacobianUpdate | None = None) -> PadServoOutput:
        self.velocity = np.zeros(len(DOF))
        return PadServoOutput(self.velocity.copy(), status, self.sequencer.index, ncc,
                              self.estimator.condition(), update, message)

    def update(self, stamp_s: float, image: np.ndarray) -> PadServoOutput:
        cfg = self.config
        p = np.asarray(image, dtype=float).ravel()
        if p.size != self.estimator.shape[0] or not np.all(np.isfinite(p)):
            self._last = None  # no image change to learn from across a bad frame
            return self._stop(ServoStatus.BAD_INPUT, math.nan,
                              f"image of {p.size} values, finite: {bool(np.all(np.isfinite(p)))}")
        dt = 0.0 if self._last is None else stamp_s - self._last[0]
        update = None
        if self._last is not None and dt > 0 and cfg.update_jacobian:
            # u(k) of eq. (5): the pose increment this servo commanded between the two images
            update = self.estimator.update(p - self._last[1], self.velocity * dt)
        self._last = (stamp_s, p)
        if p.sum() < cfg.contact_min:
            self._integral[:] = 0.0
            self.velocity = np.array([0.0, cfg.back_off_speed_m_s, 0.0])
            if self.sequencer.timed_out(stamp_s):
                return self._stop(ServoStatus.FAILED, math.nan, f"step "
                                  f"{self.sequencer.failed_step}: no contact within "
                                  f"{cfg.sequencer.step_timeout_s:g} s", update)
            return PadServoOutput(self.velocity.copy(), ServoStatus.NO_CONTACT,
                                  self.sequencer.index, math.nan, self.estimator.condition(),
                                  update, "no contact: backing off")
        ncc = self.sequencer.observe(stamp_s, image)
        if self.sequencer.failed_step is not None:
            return self._stop(ServoStatus.FAILED, ncc, f"step {self.sequencer.failed_step} not "
                                                       f"matched within "
                                                       f"{cfg.sequencer.step_timeout_s:g} s",
                              update)
        if self.sequencer.done:
            return self._stop(ServoStatus.COMPLETE, ncc, "every step matched", update)
        e = self.sequencer.desired.astype(float).ravel() - p
        try:
            J_pinv = damped_pseudo_inverse(self.estimator.J, cfg.pi.damping)
        except np.linalg.LinAlgError:
            J_pinv = None
        if J_pinv is None or not np.all(np.isfinite(J_pinv)):
            return self._stop(ServoStatus.BAD_JACOBIAN, ncc, "the estimate cannot be inverted",
                              update)
        Ti = cfg.pi.integral_time_s
        integral = self._integral + e * (dt if dt > 0 else 0.0)
        drive = e + (integral / Ti if Ti > 0 else 0.0)
        v = self.gain * (J_pinv @ drive)  # eq. (4)
        saturated = np.abs(v) > self.v_max
        if not saturated.any():
            self._integral = integral  # anti-windup: integrate only while unsaturated
        v = np.clip(v, -self.v_max, self.v_max)
        if not np.all(np.isfinite(v)):
            return self._stop(ServoStatus.BAD_JACOBIAN, ncc, "non-finite command", update)
        self.velocity = v
        return PadServoOutput(v.copy(), ServoStatus.FOLLOWING, self.sequencer.index, ncc,
                              self.estimator.condition(), update)
