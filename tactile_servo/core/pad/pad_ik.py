"""Pad velocity commands to joint commands for paper 001's robot, on a pinocchio model. No ROS.

The servo commands the pad, never joints: a velocity ``v = (y_dot, z_dot, roll_dot)`` of the
pad's sensing face (frame ``pad_face`` of ``pad_robot.urdf``; y, z in the world [m/s], roll about
the world x axis [rad/s]). :class:`PadCommander` integrates it into a target pose of the face,

    r_target(k) = r_target(k-1) + v(k) dt(k),   dt(k) = clip(t(k) - t(k-1), 0, max_step_s)

(``t``: the commands' stamps; the first command only anchors the time), and
:class:`PadIk` solves the joints that put the face there by damped Newton steps on the face's
frame Jacobian, ``dq = (J^T J + lambda^2 I)^-1 J^T (r_target - r(q))``, within the URDF's
position limits and the velocity limits over ``dt``. The roll axis is 5 mm above the face, so a
roll moves the face along y and z too: the IK compensates (the joint values are not the pose).

The target starts at the face pose of the first measured joint state (:meth:`PadCommander.start`)
and is pulled back to the pose reached when a limit stops the joints (no wind-up at a limit).
Beyond a limit, a stage that cannot follow (the pad pressed against the object, the motor at
its force) would let an integrated target run away from it, and the motor would then press with
all it has: with ``max_lead`` the target is kept within that of the face's measured pose
(:meth:`PadCommander.track`, the measured joints of the frame each command answers).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from tactile_servo.core.commands import LAST_VALID_REPEATED, CommandAnswer
from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.errors import InputError, Rejection
from tactile_servo.core.robot import PAD_FACE_FRAME, PAD_JOINT_NAMES, pad_urdf_path

__all__ = ["PadIkConfig", "PadIk", "PadCommanderConfig", "PadCommander", "POSE_AXES"]

POSE_AXES = ("y", "z", "roll")  # the pad pose and velocity components, in this order


@dataclass
class PadIkConfig:
    damping: float = param(1e-6, "damping lambda of the Newton step", low=0.0, high=1.0)
    iterations: int = param(10, "most Newton iterations per solve", low=1, high=1000,
                            integer=True)
    tolerance: float = param(1e-10, "stop iterating below this pose error (m, rad)", low=0.0,
                             high=1.0)
    velocity_limit_scale: float = param(1.0, "scale on the URDF velocity limits", low=0.01,
                                        high=1.0)


class PadIk:
    """Forward and inverse kinematics of the pad face (pose y, z, roll) for the pad robot."""

    def __init__(self, urdf_path, config: PadIkConfig):
        self.config = config
        self.model = pin.buildModelFromUrdf(str(urdf_path))
        self.data = self.model.createData()
        missing = [n for n in PAD_JOINT_NAMES if not self.model.existJointName(n)]
        if missing:
            raise ValueError(f"joints {missing} are not in {urdf_path}")
        ids = [self.model.getJointId(n) for n in PAD_JOINT_NAMES]
        self.q_index = np.array([self.model.idx_qs[j] for j in ids])
        self.v_index = np.array([self.model.idx_vs[j] for j in ids])
        self.lower = self.model.lowerPositionLimit[self.q_index].copy()
        self.upper = self.model.upperPositionLimit[self.q_index].copy()
        self.max_velocity = self.model.velocityLimit[self.v_index] * config.velocity_limit_scale
        self.frame = self.model.getFrameId(PAD_FACE_FRAME)

    def _full(self, q: np.ndarray) -> np.ndarray:
        full = pin.neutral(self.model)
        full[self.q_index] = q
        return full

    def pose(self, q: np.ndarray) -> np.ndarray:
        """The face's (y, z, roll) for joint positions ``q`` (PAD_JOINT_NAMES order)."""
        pin.framesForwardKinematics(self.model, self.data, self._full(np.asarray(q, float)))
        m = self.data.oMf[self.frame]
        R = m.rotation
        return np.array([m.translation[1], m.translation[2], math.atan2(R[2, 1], R[1, 1])])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """d(y, z, roll)/dq (3 x 3), from the face's frame Jacobian (world-aligned)."""
        full = self._full(np.asarray(q, float))
        J = pin.computeFrameJacobian(self.model, self.data, full, self.frame,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J[[1, 2, 3]][:, self.v_index]

    def solve(self, target: np.ndarray, q_start: np.ndarray, dt_s: float) -> np.ndarray:
        """Joints that bring the face to ``target`` from ``q_start``, within the position limits
        and ``max_velocity * dt_s`` of ``q_start``."""
        cfg = self.config
        q = np.asarray(q_start, dtype=float).copy()
        step_max = self.max_velocity * max(dt_s, 0.0)
        lo = np.maximum(self.lower, q_start - step_max)
        hi = np.minimum(self.upper, q_start + step_max)
        for _ in range(cfg.iterations):
            error = target - self.pose(q)
            error[2] = math.remainder(error[2], 2 * math.pi)
            if float(np.linalg.norm(error)) < cfg.tolerance:
                break
            J = self.jacobian(q)
            dq = np.linalg.solve(J.T @ J + cfg.damping**2 * np.eye(3), J.T @ error)
            q = np.clip(q + dq, lo, hi)
        return q


@dataclass
class PadCommanderConfig:
    """The ``pad_ik`` node's parameters."""

    ik: PadIkConfig = field(default_factory=PadIkConfig)
    max_step_s: float = param(0.05, "longest time one velocity command is integrated over (a "
                              "gap in the commands does not become a jump)", unit="s",
                              low=1e-4, high=10.0)
    urdf_file: str = param("", "robot URDF ('' = the simulated pad robot's, from the package "
                           "share)")
    max_lead: list[float] = param([0.0, 0.0, 0.0], "most the target pose may lead the face's "
                                  "measured pose (y, z [m], roll [rad]); 0: no bound (the target "
                                  "integrates the commands alone)", low=0.0, high=1.0)

    def check(self):
        if len(self.max_lead) != len(POSE_AXES):
            raise ConfigError("max_lead", self.max_lead, f"{len(POSE_AXES)} values (y, z, roll)")


class PadCommander:
    """Pad velocity commands -> joint commands, holding the last valid one: what the ``pad_ik``
    node and the in-process loop run."""

    def __init__(self, config: PadCommanderConfig):
        self.config = config
        self.ik = PadIk(config.urdf_file or pad_urdf_path(), config.ik)
        self.reset()

    def reset(self) -> None:
        self.q: np.ndarray | None = None
        self.target: np.ndarray | None = None
        self.last_stamp_s: float | None = None
        self.measured_pose: np.ndarray | None = None  # the face's, at the last track()
        self.lead_clamps = 0  # commands whose target the measured pose bounded

    @property
    def started(self) -> bool:
        return self.q is not None

    def start(self, q_measured: np.ndarray) -> None:
        """Anchor at the measured joint positions (the first joint state)."""
        q = np.asarray(q_measured, dtype=float)
        if q.shape != (3,) or not np.all(np.isfinite(q)):
            raise InputError("position", f"3 finite joint positions expected, got {q.tolist()}")
        self.q = np.clip(q, self.ik.lower, self.ik.upper)
        self.target = self.ik.pose(self.q)

    def track(self, q_measured: np.ndarray) -> None:
        """The measured joints of the frame the next command answers: its target stays within
        ``max_lead`` of their face pose."""
        q = np.asarray(q_measured, dtype=float)
        if q.shape == (3,) and np.all(np.isfinite(q)):
            self.measured_pose = self.ik.pose(q)

    def command(self, velocity: np.ndarray, stamp_s: float) -> np.ndarray:
        """The joint command for pad velocity ``velocity`` at ``stamp_s``; InputError (naming
        the component) keeps the last command."""
        if not self.started:
            raise InputError("joint_states", "no measured joint state yet to start from")
        v = np.asarray(velocity, dtype=float)
        for axis, value in zip(POSE_AXES, v):
            if not math.isfinite(value):
                raise InputError(axis, f"velocity {value} is not finite")
        dt = 0.0 if self.last_stamp_s is None else \
            min(max(stamp_s - self.last_stamp_s, 0.0), self.config.max_step_s)
        self.last_stamp_s = max(stamp_s, self.last_stamp_s or -math.inf)
        target = self.target + v * dt
        lead = np.asarray(self.config.max_lead, dtype=float)
        if self.measured_pose is not None and np.any(lead > 0):
            bounded = np.where(lead > 0, np.clip(target, self.measured_pose - lead,
                                                 self.measured_pose + lead), target)
            if not np.array_equal(bounded, target):
                self.lead_clamps += 1
            target = bounded
        q = self.ik.solve(target, self.q, dt)
        reached = self.ik.pose(q)
        # a limit stopped the joints: the target stays where they got (no wind-up)
        self.target = np.where(np.abs(reached - target) > 1e-7, reached, target)
        self.q = q
        return q

    def answer(self, velocity: np.ndarray, stamp_s: float) -> CommandAnswer:
        """The node's rule for one velocity command: the new joint command, or for one that is
        rejected (not finite, before any joint state) the last valid one again."""
        try:
            return CommandAnswer(self.command(velocity, stamp_s))
        except InputError as exc:
            return CommandAnswer(self.q, Rejection(exc, LAST_VALID_REPEATED))
