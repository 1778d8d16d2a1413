"""The tactile servo of paper 001: follow a demonstrated sequence of pressure images. No ROS.

Per pressure image (the pad's frame, flattened to ``p``, n tactels):

1. **Step switching** (:class:`StepSequencer`): the desired image is the demonstration's current
   step; when the normalised cross-correlation of the observed image with it reaches
   ``ncc_threshold`` (0.9, the paper's), the next step becomes the desired one, until every
   step is matched. A step not matched within ``step_timeout_s`` ends the run as a failure
   naming the step (never a hang). Beyond the paper, a **travel gate** (``travel_window_m``):
   a step is accepted only where the servo's own travel since it matched the first step (the
   integral of the pose increments it commanded: odometry, not the robot's state) is within the
   window of the taught travel to that step. Images along a bead pattern repeat (NCC >= 0.9
   more than 10 mm apart on every shipped object), so without it a pad that slid one bead on
   "matches" steps where it is not.
2. **Jacobian update** (eq. 11-12,
   :class:`tactile_servo.core.pad.tactile_jacobian.JacobianEstimator`) from the image change
   since the last image and the pose increment the servo commanded in between (its own command:
   it never sees the robot's state). Off for the conventional
   fixed-Jacobian baseline (``update_jacobian: false``).
3. **PI law** (eq. 4): ``u = K J^+ (e + (1/T_i) int e dt)``, ``e = p_des - p_cur``, with the
   damped pseudo-inverse of the estimate, the integral frozen while the command saturates
   (anti-windup), each DoF's velocity clipped to its limit. ``u`` is a pad velocity (y, z in m/s,
   roll in rad/s); the IK turns the pose it integrates to joint commands. Beyond the paper, an
   optional square-wave excitation (``pi.excitation``) is added to it, so that the update keeps
   seeing motion along every DoF (persistent excitation).

Beyond the paper, each optional (docs/jacobian_servo.md has what each one does measured):

* a **scan for the start** (``search``, :mod:`tactile_servo.core.pad.start_search`) when the
  first image does not match the first step, and the same scan after a **retreat**: a step not
  matched within ``step_timeout_s`` sends the desired step ``recovery_steps`` back, a bounded
  number of times per place (``~/rearm`` takes the same path);
* a **feed-forward** of the taught velocity (``pi.feed_forward``) and a **pull** towards the
  taught depth and roll (``pi.travel_gain_z_roll``);
* a **path Jacobian** (:mod:`tactile_servo.core.pad.path_jacobian`): the estimate's prior at the
  desired step, the update correcting it;
* the **contact-force limit** (``force``, :mod:`tactile_servo.core.pad.contact_force`): the law
  backs off above its soft limit, a watchdog lifts the pad at the limit whatever the state.

Without contact (total pressure below ``contact_min``) the servo backs off: it commands
``back_off_speed_m_s`` away from the object (+z: the z stage's positive direction lifts the pad)
and holds y and roll, the integral is cleared, and the step's time limit keeps running (a
contact that does not come back ends the run as a failure). A non-finite image or an unusable estimate stops the pad (zero velocity) with the
cause in the status.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from tactile_servo.core.config import ConfigError, check_live_change, param
from tactile_servo.core.errors import InputError
from tactile_servo.core.pad.contact_force import (ContactForceConfig, ContactForceLimit,
                                                   image_force_n)
from tactile_servo.core.pad.ncc import normalized_cross_correlation
from tactile_servo.core.pad.start_search import SearchPhase, StartSearch, StartSearchConfig
from tactile_servo.core.pad.path_jacobian import PathJacobian
from tactile_servo.core.pad.tactile_jacobian import (JacobianEstimator, JacobianEstimatorConfig,
                                                     JacobianUpdate, UpdateStatus,
                                                     damped_pseudo_inverse)

__all__ = ["DemonstrationError", "Demonstration", "SequencerConfig", "StepSequencer",
           "PiConfig", "JacobianServoConfig", "taught_velocity", "taught_y_slope", "ServoStatus",
           "PadServoOutput",
           "JacobianServo"]

DOF = ("y", "z", "roll")


class DemonstrationError(InputError):
    """A demonstration file cannot be used; ``field`` names what is wrong."""


@dataclass
class Demonstration:
    """The taught sequence: one desired pressure image per step (rows x cols, the pad's unit),
    the rate they were taken at, where they came from, and the taught joint positions (y, z,
    roll): how far the teach run had moved at each step, which the travel gate and the pull
    compare with the servo's own travel, and the evaluation with the pad's pose."""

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
    travel_window_m: float = param(0.0, "beyond the paper (0 = its rule alone): a step is "
                                   "accepted only if the servo's commanded travel (y, z) since "
                                   "the first step matched is within this of the taught travel "
                                   "to the step", unit="m", low=0.0, high=1.0)
    first_step_ncc: float = param(0.0, "beyond the paper (0 = ncc_threshold): the first step "
                                  "needs this NCC, so that the servo has arrived at the taught "
                                  "start where the travel gate takes its origin", low=0.0,
                                  high=1.0)
    lookback_steps: int = param(0, "beyond the paper (0 = its rule alone): a step also needs "
                                "the observed image to correlate at least as well with it as "
                                "with the step this many steps back, so that the desired step "
                                "cannot run ahead of a pad that has stopped", low=0,
                                high=100000, integer=True)
    max_steps_per_image: int = param(1, "beyond the paper (1 = its rule): one image may match "
                                     "this many steps in a row (each at the threshold and "
                                     "within the travel gate), so that a pad delayed at one "
                                     "place catches up with the taught pace", low=1, high=1000,
                                     integer=True)
    recovery_steps: int = param(0, "beyond the paper (0 = its rule: a time-out ends the run): a "
                                "step not matched within step_timeout_s sends the desired step "
                                "back this many steps (the pad follows it back along the taught "
                                "path) to try again", low=0, high=100000, integer=True)
    recovery_attempts: int = param(3, "most retries from one timed-out step; one more time-out "
                                   "there ends the run", low=0, high=1000, integer=True)


class StepSequencer:
    """Which demonstrated step is desired now; call :meth:`observe` once per image."""

    def __init__(self, demonstration: Demonstration, config: SequencerConfig):
        self.demo = demonstration
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.index = 0
        self.travel_origin: np.ndarray | None = None  # the servo's travel at the first match
        self.travel_rejections = 0  # image matches the travel gate refused
        self.step_started_s: float | None = None
        self.ncc_at_switch: list[float] = []
        self.failed_step: int | None = None
        self.last_ncc = math.nan
        self.recoveries = 0  # retreats after a time-out, in all
        self._retries_at: dict[int, int] = {}  # timed-out step -> retreats from it
        # after a retreat: the step retreated to needs first_step_ncc and no travel gate, and
        # its match takes the travel's origin anew (the object may have moved)
        self.reacquiring = False

    @property
    def done(self) -> bool:
        return self.index >= self.demo.steps

    @property
    def desired(self) -> np.ndarray:
        return self.demo.images[min(self.index, self.demo.steps - 1)]

    @property
    def on_path(self) -> bool:
        """Whether the servo's travel is anchored on the taught path: the first step matched,
        and no retreat is waiting for its match."""
        return self.travel_origin is not None and not self.reacquiring

    def taught_travel(self, index: int) -> np.ndarray:
        """The taught travel (y, z [m], roll [rad]) from the first step to step ``index``."""
        taught = self.demo.taught_poses
        return taught[min(index, self.demo.steps - 1)] - taught[0]

    def travel_lag(self, travel: np.ndarray) -> np.ndarray:
        """Taught travel to the desired step minus the servo's ``travel`` since the first
        match (y, z [m], roll [rad]); zero off the path (before the first match, while
        reacquiring)."""
        if not self.on_path:
            return np.zeros(3)
        return self.taught_travel(self.index) - (np.asarray(travel) - self.travel_origin)

    def expected_travel(self, index: int) -> np.ndarray | None:
        """Where the servo's travel (y, z [m], roll [rad]) puts step ``index`` (None before
        the first match)."""
        if self.travel_origin is None:
            return None
        return self.travel_origin + self.taught_travel(index)

    def travel_error(self, travel: np.ndarray | None) -> float:
        """How far (y, z) the servo's ``travel`` since the first match is from the taught
        travel to the desired step [m]; 0 before the first match or without a travel."""
        if travel is None:
            return 0.0
        return float(np.linalg.norm(self.travel_lag(travel)[:2]))

    def observe(self, stamp_s: float, image: np.ndarray,
                travel: np.ndarray | None = None) -> float:
        """The NCC of ``image`` with the desired step; advances on a match (within the travel
        gate, if on, for ``travel``: the servo's commanded y, z since its start), records a
        failure on a time-out (the index then stays on the failed step)."""
        if self.done or self.failed_step is not None:
            return self.last_ncc
        if self.step_started_s is None:
            self.step_started_s = stamp_s
        ncc, matched = self._match(stamp_s, image, travel)
        if not matched:
            self.timed_out(stamp_s)
            return ncc
        for _ in range(self.config.max_steps_per_image - 1):  # the same image, the next steps
            if self.done:
                break
            further, matched = self._match(stamp_s, image, travel)
            if not matched:
                break
            ncc = further
        return ncc  # of the last step this image matched

    def _match(self, stamp_s: float, image: np.ndarray,
               travel: np.ndarray | None) -> tuple[float, bool]:
        """Compare ``image`` with the desired step; advance if it matches."""
        ncc = normalized_cross_correlation(self.desired, image)
        self.last_ncc = ncc
        back = self.config.lookback_steps
        threshold = self.config.ncc_threshold
        anchoring = self.index == 0 or self.reacquiring
        if anchoring and self.config.first_step_ncc > 0:
            threshold = self.config.first_step_ncc
        matched = ncc >= threshold and (
            back == 0 or self.index < back or
            ncc >= normalized_cross_correlation(self.demo.images[self.index - back], image))
        window = self.config.travel_window_m
        if matched and window > 0 and not anchoring and self.travel_error(travel) > window:
            self.travel_rejections += 1
            matched = False
        if matched:
            if anchoring and travel is not None:  # the travel's origin at this step's match
                self.travel_origin = (np.asarray(travel, dtype=float)
                                      - self.taught_travel(self.index))
            self.reacquiring = False
            self.ncc_at_switch.append(ncc)
            self.index += 1
            self.step_started_s = stamp_s
        return ncc, matched

    def timed_out(self, stamp_s: float) -> bool:
        """Whether the current step has waited longer than ``step_timeout_s`` at ``stamp_s``
        (recorded as the failed step), also for frames that are not compared (no contact)."""
        if self.failed_step is None and not self.done:
            if self.step_started_s is None:
                self.step_started_s = stamp_s
            if stamp_s - self.step_started_s > self.config.step_timeout_s:
                if not self._recover(stamp_s):
                    self.failed_step = self.index
        return self.failed_step is not None

    def _recover(self, stamp_s: float) -> bool:
        """A time-out at the current step: retreat ``recovery_steps`` (never before the first
        step once it matched: the travel's origin stays) if attempts are left there."""
        cfg = self.config
        retries = self._retries_at.get(self.index, 0)
        if cfg.recovery_steps == 0 or retries >= cfg.recovery_attempts:
            return False
        self._retries_at[self.index] = retries + 1
        self._retreat(self.index)
        self.step_started_s = stamp_s
        return True

    def _retreat(self, from_step: int) -> None:
        """Desire the step ``recovery_steps`` before ``from_step`` (never before the first step
        once it matched: the travel's origin stays), whose match takes the origin anew."""
        floor = 1 if self.travel_origin is not None else 0
        self.index = max(from_step - self.config.recovery_steps, floor)
        self.reacquiring = self.travel_origin is not None
        self.recoveries += 1

    def rearm(self) -> bool:
        """After a failed step: retreat as a recovery does (``recovery_steps``; none: the failed
        step itself) and try again, the time-out counted from the next image; False if no step
        had failed."""
        if self.failed_step is None:
            return False
        self._retries_at.pop(self.failed_step, None)
        if self.config.recovery_steps:  # as a recovery: the servo scans for the step
            self._retreat(self.failed_step)
        else:
            self.index = self.failed_step
        self.failed_step = None
        self.step_started_s = None
        return True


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

    excitation: list[float] = param([0.0, 0.0, 0.0], "beyond the paper: amplitude of a square "
                                    "wave added to each DoF's velocity (y, z in m/s, roll in "
                                    "rad/s), so that the update keeps learning every column "
                                    "(persistent excitation); 0: none", low=0.0, high=1.0,
                                    live=True)
    travel_gain: float = param(0.0, "beyond the paper: once the first step matched, this times "
                               "the travel gate's error along y (taught travel to the desired "
                               "step minus the servo's own) is added to the y velocity, so that "
                               "a pad the image no longer moves is pulled along the taught path; "
                               "0: none", unit="1/s", low=0.0, high=1e4, live=True)
    feed_forward: bool = param(False, "beyond the paper: once the first step matched, the "
                               "taught velocity (y, z) at the desired step is added to the "
                               "command, so that the image feedback corrects around the taught "
                               "motion instead of producing it (lower gains then track)",
                               live=True)
    travel_gain_z_roll: list[float] = param([0.0, 0.0], "beyond the paper: as travel_gain, "
                                            "for z and roll: the pad is pulled towards the "
                                            "taught depth and roll of the desired step (the "
                                            "teach run's measured stages); 0: none",
                                            unit="1/s", low=0.0, high=1e4, live=True)
    image_y_off_path: bool = param(True, "with the pull on: keep the image's own y correction "
                                   "while the travel gate's error exceeds its window (false: "
                                   "only the pull moves y until the pad is back within it)",
                                   live=True)
    excitation_hz: list[float] = param([5.0, 7.0, 3.0], "the square waves' frequencies (y, z, "
                                       "roll), different so that the DoF are told apart",
                                       unit="Hz", low=0.01, high=1000.0)

    def check(self):
        for name in ("gain", "max_velocity", "excitation", "excitation_hz"):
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
    stage_time_constant_s: float = param(0.0, "beyond the paper (0 = eq. 5's u(k), the "
                                         "commanded increment): the update learns from the "
                                         "increment a first-order lag of this time constant "
                                         "makes of the commanded pose (the stages' own lag)",
                                         unit="s", low=0.0, high=10.0)
    taught_y_column: bool = param(False, "beyond the paper: the estimate's y column is the "
                                  "demonstration's own image slope along y at the desired step "
                                  "(central differences over taught_slope_m), the update "
                                  "(eq. 11-12) learning z and roll around it")
    taught_slope_m: float = param(0.001, "half the span of the demonstration's slope along y "
                                  "and of its taught velocity (feed-forward)",
                                  unit="m", low=1e-5, high=0.1)
    path_prior_always: bool = param(True, "with a path Jacobian: its window at the desired "
                                    "step is the estimate's prior at every image (true), or "
                                    "it restarts the estimate at each retreat only (false)")
    pi: PiConfig = field(default_factory=PiConfig)
    sequencer: SequencerConfig = field(default_factory=SequencerConfig)
    estimator: JacobianEstimatorConfig = field(default_factory=JacobianEstimatorConfig)
    force: ContactForceConfig = field(default_factory=ContactForceConfig)
    search: StartSearchConfig = field(default_factory=StartSearchConfig)


NO_UPDATE = "NONE"  # a status's update field when no update was made at this image


class ServoStatus(enum.Enum):
    FOLLOWING = "FOLLOWING"
    COMPLETE = "COMPLETE"  # every step matched: the pad stops
    FAILED = "FAILED"  # a step timed out: the pad stops
    NO_CONTACT = "NO_CONTACT"  # backing off
    BAD_INPUT = "BAD_INPUT"  # a non-finite image: the pad stops
    BAD_JACOBIAN = "BAD_JACOBIAN"  # the estimate cannot be inverted: the pad stops
    PAUSED = "PAUSED"  # paused by the user: the pad stops
    FORCE_LIMIT = "FORCE_LIMIT"  # the contact force reached its limit: the watchdog lifts the pad
    SEARCHING = "SEARCHING"  # scanning along y for a step's image (the start, after a retreat)


@dataclass(frozen=True)
class PadServoOutput:
    velocity: np.ndarray  # (3,) y, z [m/s], roll [rad/s], finite and within the limits
    status: ServoStatus
    step: int  # index of the desired step
    ncc: float
    condition: float  # of the Jacobian estimate
    update: JacobianUpdate | None
    message: str = ""
    travel_error_m: float = 0.0  # the travel gate's measure for the desired step
    contact_force_n: float = math.nan  # the image's total force (NaN: no usable image)
    recoveries: int = 0  # the sequencer's retreats after a time-out so far

    def status_values(self, steps_total: int) -> dict:
        """This output as ``controller/jacobian_status`` carries it, typed (one writer: the
        node publishes it, the in-process driver records it; the message goes to the node's
        state on /diagnostics)."""
        u = self.update
        vy, vz, vroll = (float(v) for v in self.velocity)
        return {"status": self.status.value, "step": int(self.step),
                "steps_total": int(steps_total), "ncc": float(self.ncc),
                "condition": float(self.condition),
                "update": u.status.value if u is not None else NO_UPDATE,
                "update_norm": float(u.change_norm) if u is not None else 0.0,
                "velocity_y": vy, "velocity_z": vz, "velocity_roll": vroll,
                "travel_error": float(self.travel_error_m),
                "contact_force": float(self.contact_force_n),
                "recoveries": int(self.recoveries)}


def _span_steps(demo: Demonstration, half_span_m: float) -> tuple[np.ndarray, np.ndarray]:
    """For each step, the first and last steps within ``half_span_m`` of it along y."""
    y = demo.taught_poses[:, 0]
    lo = np.searchsorted(y, y - half_span_m).clip(0, demo.steps - 1)
    hi = (np.searchsorted(y, y + half_span_m, side="right") - 1).clip(0, demo.steps - 1)
    return lo, hi


def taught_velocity(demo: Demonstration, half_span_m: float) -> np.ndarray:
    """(steps, 3) the teach run's velocity at each step (y, z [m/s]; roll 0: the teacher holds
    it, its measured wobble is not a motion): central differences of the taught poses between
    the steps ``half_span_m`` along y before and after it, over their time at the taught rate."""
    lo, hi = _span_steps(demo, half_span_m)
    v = np.zeros((demo.steps, len(DOF)))
    ok = hi > lo
    v[ok, :2] = ((demo.taught_poses[hi[ok], :2] - demo.taught_poses[lo[ok], :2])
                 * demo.rate_hz / (hi[ok] - lo[ok])[:, None])
    return v


def taught_y_slope(demo: Demonstration, half_span_m: float) -> np.ndarray:
    """(steps, n) the demonstration's image change per metre along y at each step: central
    differences between the steps ``half_span_m`` before and after it (one-sided at the ends).
    The taught joints' y is the face's along the path (the teach run holds roll at zero)."""
    y = demo.taught_poses[:, 0]
    images = demo.images.reshape(demo.steps, -1).astype(float)
    lo, hi = _span_steps(demo, half_span_m)
    span = y[hi] - y[lo]
    slope = np.zeros_like(images)
    ok = span > 0
    slope[ok] = (images[hi[ok]] - images[lo[ok]]) / span[ok, None]
    return slope


class JacobianServo:
    """Images in, pad velocities out; call :meth:`update` once per pressure image."""

    def __init__(self, J0: np.ndarray, demonstration: Demonstration,
                 config: JacobianServoConfig, path: PathJacobian | None = None):
        self.config = config
        self.estimator = JacobianEstimator(J0, config.estimator)
        n = self.estimator.shape[0]
        if demonstration.images[0].size != n:
            raise DemonstrationError("images", f"{demonstration.images[0].size} tactels per "
                                               f"image, the Jacobian has {n} rows")
        if path is not None and path.tactels != n:
            raise DemonstrationError("path_jacobian", f"{path.tactels} tactels, the "
                                                      f"demonstration has {n}")
        self.path = path  # the prior along the taught path; None: the paper's estimate alone
        along = demonstration.taught_poses[:, 0] - demonstration.taught_poses[0, 0]
        self._along = along  # each step's distance along y from the taught start
        self.sequencer = StepSequencer(demonstration, config.sequencer)
        self.force_limit = ContactForceLimit(config.force)
        self.search = StartSearch(config.search)
        self._taught_slope = taught_y_slope(demonstration, config.taught_slope_m) \
            if config.taught_y_column else None
        self._taught_velocity = taught_velocity(demonstration, config.taught_slope_m)
        self._use_pi(config.pi)
        self.paused = False  # a reset leaves a pause as it is
        self.reset()

    def _use_pi(self, pi: PiConfig) -> None:
        self.gain = np.asarray(pi.gain, dtype=float)
        self.v_max = np.asarray(pi.max_velocity, dtype=float)
        self.excitation = np.asarray(pi.excitation, dtype=float)
        self.excitation_hz = np.asarray(pi.excitation_hz, dtype=float)

    def retune(self, config: JacobianServoConfig) -> None:
        """New PI gains, integral time or velocity limits (the live parameters of
        :class:`PiConfig`), used from the next image on; ConfigError if a structural one
        differs."""
        self.config = check_live_change(self.config, config)
        self._use_pi(config.pi)
        self.force_limit.config = config.force

    def reset(self) -> None:
        self.estimator.reset()
        self.sequencer.reset()
        self.force_limit.reset()
        self.search.reset()
        self._integral = np.zeros(self.estimator.shape[0])
        self._correction = np.zeros(self.estimator.shape)  # the update's, on the path's prior
        self._last: tuple[float, np.ndarray] | None = None  # (stamp, image) of the last update
        self.velocity = np.zeros(len(DOF))  # commanded since the last image
        self.travel = np.zeros(len(DOF))  # the integral of the commanded velocity (odometry)
        self._stage = np.zeros(len(DOF))  # the travel through the stage's modelled lag
        self._start_s: float | None = None  # the first image's stamp (the excitation's phase)
        self._recoveries_seen = 0  # the sequencer's retreats answered with a scan
        self._search_step = 0  # the step the scan looks for

    def pause(self, paused: bool) -> str:
        """Pause (the pad stops, images are not used) or resume: on resume nothing learnt
        across the pause (no image change, no integral) and the current step's time-out counts
        from the next image. Returns what happened."""
        if paused == self.paused:
            return "already paused" if paused else "not paused"
        self.paused = paused
        self._last = None
        self._integral[:] = 0.0
        self.sequencer.step_started_s = None
        return "paused: pad stopped" if paused else f"resumed at step {self.sequencer.index}"

    def rearm(self) -> str:
        """After a failed step (the servo halted): servo again, the failed step retried with
        the estimate as it is; ValueError if it had not halted."""
        failed = self.sequencer.failed_step
        if not self.sequencer.rearm():
            raise ValueError(f"not halted (step {self.sequencer.index}): nothing to re-arm")
        self._last = None
        self._integral[:] = 0.0
        return f"re-armed at step {self.sequencer.index} (failed at {failed})"

    def _use_prior(self) -> None:
        """With a path Jacobian: the estimate is the desired step's window plus the update's
        correction (learnt on the way, carried along)."""
        if self.path is None or not self.config.path_prior_always:
            return
        step = min(self.sequencer.index, self.sequencer.demo.steps - 1)
        self._prior = self.path.at(float(self._along[step]))
        self.estimator.J = self._prior + self._correction

    def _restart_estimate(self) -> None:
        """At a retreat, without the prior at every image: the estimate starts again from the
        path Jacobian's window at the step retreated to (W as at the start)."""
        if self.path is None or self.config.path_prior_always:
            return
        step = min(self.sequencer.index, self.sequencer.demo.steps - 1)
        self.estimator.reset()
        self.estimator.J = self.path.at(float(self._along[step]))

    def _keep_correction(self, update: JacobianUpdate) -> None:
        if self.path is None or not self.config.path_prior_always:
            return
        if update.status is UpdateStatus.RESET_DIVERGED:
            self._correction[:] = 0.0
        else:
            self._correction = self.estimator.J - self._prior

    def _search(self, ncc: float) -> float | None:
        """The scan's y velocity, or None: the image law's turn. A scan begins at the start if
        the first image is far from the first step's, and after every retreat (around where
        the travel puts the step retreated to); it ends at the best place, or when the
        sequencer matches the step."""
        seq, search = self.sequencer, self.search
        travel_y = float(self.travel[0])
        if seq.recoveries != self._recoveries_seen:  # a retreat since the last image
            self._recoveries_seen = seq.recoveries
            self._integral[:] = 0.0
            self._restart_estimate()
            if search.config.range_m > 0 or search.config.retreat_range_m > 0:
                centre = seq.expected_travel(seq.index)
                search.begin(travel_y, travel_y if centre is None else float(centre[0]),
                             retreat=True)
                self._search_step = seq.index
        elif seq.index == 0 and search.phase is SearchPhase.IDLE:
            if search.needed(ncc):
                search.begin(travel_y, travel_y)
                self._search_step = 0
            else:
                search.abort()
        if search.active and seq.index != self._search_step:
            search.abort()  # matched on the way
        return search.velocity_y(travel_y, ncc)

    def _stop(self, status: ServoStatus, ncc: float, message: str,
              update: JacobianUpdate | None = None) -> PadServoOutput:
        self.velocity = np.zeros(len(DOF))
        return PadServoOutput(self.velocity.copy(), status, self.sequencer.index, ncc,
                              self.estimator.condition(), update, message)

    def update(self, stamp_s: float, image: np.ndarray) -> PadServoOutput:
        """One image in, one command out: the law (:meth:`_follow`), then the force watchdog,
        which no state of the law overrides (a paused or halted pad pressing too hard is
        lifted too)."""
        out = self._follow(stamp_s, image)
        p = np.asarray(image, dtype=float)
        force = self.force_limit.measure(p) if np.all(np.isfinite(p)) else math.nan
        velocity, halted = self.force_limit.guard(out.velocity, force)
        out = replace(out, contact_force_n=force, recoveries=self.sequencer.recoveries)
        if not halted:
            return out
        self.velocity = velocity
        self._integral[:] = 0.0
        lifting = (f"contact force {force:.1f} N at its limit {self.config.force.limit_n:g} N: "
                   f"lifting the pad")
        if out.status in (ServoStatus.COMPLETE, ServoStatus.FAILED):  # the run's end stays told
            return replace(out, velocity=velocity.copy(), message=f"{out.message}; {lifting}")
        return replace(out, velocity=velocity.copy(), status=ServoStatus.FORCE_LIMIT,
                       message=lifting)

    def _follow(self, stamp_s: float, image: np.ndarray) -> PadServoOutput:
        cfg = self.config
        if self.paused:
            return self._stop(ServoStatus.PAUSED, math.nan, "paused: pad stopped")
        p = np.asarray(image, dtype=float).ravel()
        if p.size != self.estimator.shape[0] or not np.all(np.isfinite(p)):
            self._last = None  # no image change to learn from across a bad frame
            return self._stop(ServoStatus.BAD_INPUT, math.nan,
                              f"image of {p.size} values, finite: {bool(np.all(np.isfinite(p)))}")
        dt = 0.0 if self._last is None else stamp_s - self._last[0]
        update = None
        if self._taught_slope is not None:  # the y column where the pad should be
            self.estimator.J[:, 0] = self._taught_slope[min(self.sequencer.index,
                                                            self.sequencer.demo.steps - 1)]
        self._use_prior()
        if self._last is not None and dt > 0:
            self.travel = self.travel + self.velocity * dt
            # u(k) of eq. (5): the pose increment this servo commanded between the images, or,
            # with the stage's lag modelled, the increment a first-order lag of it made
            u = self.velocity * dt
            tau = cfg.stage_time_constant_s
            if tau > 0:
                u = (1.0 - math.exp(-dt / tau)) * (self.travel - self._stage)
            self._stage = self._stage + u
            if cfg.update_jacobian:
                update = self.estimator.update(p - self._last[1], u)
                self._keep_correction(update)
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
        ncc = self.sequencer.observe(stamp_s, image, self.travel)
        self._use_prior()  # the desired step may have moved on
        if self.sequencer.failed_step is not None:
            return self._stop(ServoStatus.FAILED, ncc, f"step {self.sequencer.failed_step} not "
                                                       f"matched within "
                                                       f"{cfg.sequencer.step_timeout_s:g} s",
                              update)
        if self.sequencer.done:
            return self._stop(ServoStatus.COMPLETE, ncc, "every step matched", update)
        vy = self._search(ncc)
        if vy is not None:
            self.sequencer.step_started_s = stamp_s  # the step's time-out counts after the scan
            self._integral[:] = 0.0
            scan = self.force_limit.respect(np.array([vy, 0.0, 0.0]),
                                            image_force_n(p, cfg.force.tactel_area_m2))
            self.velocity = np.clip(scan, -self.v_max, self.v_max)
            return PadServoOutput(self.velocity.copy(), ServoStatus.SEARCHING,
                                  self.sequencer.index, ncc, self.estimator.condition(), update,
                                  f"searching step {self.sequencer.index}'s image: "
                                  f"{self.search.phase.value}, best NCC "
                                  f"{self.search.best_ncc:.3f}")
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
        if cfg.pi.travel_gain > 0:
            lag = self.sequencer.travel_lag(self.travel)
            window = cfg.sequencer.travel_window_m
            if not cfg.pi.image_y_off_path and window > 0 and np.linalg.norm(lag[:2]) > window:
                v[0] = 0.0  # off the taught path: the path alone brings the pad back
            v[0] += cfg.pi.travel_gain * lag[0]
        if any(g > 0 for g in cfg.pi.travel_gain_z_roll):
            v[1:] += np.asarray(cfg.pi.travel_gain_z_roll) * self.sequencer.travel_lag(
                self.travel)[1:]
        if cfg.pi.feed_forward and self.sequencer.on_path:
            v = v + self._taught_velocity[min(self.sequencer.index,
                                              self.sequencer.demo.steps - 1)]
        if np.any(self.excitation > 0):
            if self._start_s is None:
                self._start_s = stamp_s
            phase = 2.0 * math.pi * self.excitation_hz * (stamp_s - self._start_s)
            v = v + self.excitation * np.where(np.sin(phase) >= 0.0, 1.0, -1.0)
        v = self.force_limit.respect(v, image_force_n(p, cfg.force.tactel_area_m2))
        v = np.clip(v, -self.v_max, self.v_max)
        if not np.all(np.isfinite(v)):
            return self._stop(ServoStatus.BAD_JACOBIAN, ncc, "non-finite command", update)
        self.velocity = v
        return PadServoOutput(v.copy(), ServoStatus.FOLLOWING, self.sequencer.index, ncc,
                              self.estimator.condition(), update,
                              travel_error_m=self.sequencer.travel_error(self.travel))
