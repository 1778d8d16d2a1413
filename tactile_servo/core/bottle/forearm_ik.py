"""Forearm tilt to joint commands by damped least squares on a pinocchio model, no ROS.

The controllers command ``alpha``, the forearm's tilt (paper 000, Fig. 6: positive lifts the
wrist end). The task frame is ``forearm_link`` (origin on the elbow axis, x along the forearm):

* orientation: ``R_des = R_y(-alpha) R_ref``, the reference orientation (level, skin up) pitched
  about the world y axis by ``alpha``; a two-axis command also rolls the forearm about its own
  x axis by ``beta`` first, ``R_des = R_y(-alpha) R_ref R_x(beta)`` (positive: the skin's +y
  edge up, which rolls a ball back towards -y);
* position: the origin stays at ``p_ref`` (by default where it starts; a reference trajectory can
  move it, e.g. to carry the forearm level while balancing, Fig. 9).

Each solve iterates the weighted damped least-squares step over the active joints
(shoulder x 3, elbow, forearm roll; the wrist is held):

.. math:: \\Delta q = (J^T W J + \\lambda I)^{-1} J^T W e, \\qquad
          e = \\begin{bmatrix} p_{ref} - p \\\\ \\log_3(R_{des} R^T) \\end{bmatrix}

(``J`` the frame Jacobian in the world-aligned frame), clipping to the joint limits after each
step. The result is then limited to the joint velocity limits relative to the previous command.
A target the arm cannot reach within ``reach_tolerance`` raises :class:`IkError`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv as _dposv

from tactile_servo.core.bottle.trajectory import ReferenceTrajectoryConfig, reference_offset
from tactile_servo.core.commands import LAST_VALID_REPEATED, CommandAnswer
from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.errors import InputError, Rejection
from tactile_servo.core.robot import ARM_JOINT_NAMES, arm_urdf_path

__all__ = ["IkConfig", "IkError", "ForearmIk", "StaleCommandConfig", "ForearmCommanderConfig",
           "ForearmCommander",
           "ACTIVE_JOINTS", "TASK_FRAME"]

ACTIVE_JOINTS = ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow", "forearm_roll")
TASK_FRAME = "forearm_link"


class IkError(InputError):
    """The target cannot be met; ``field`` names the input that asked for it."""


@dataclass
class IkConfig:
    alpha_limit_rad: float = param(0.35, "largest |alpha| accepted", unit="rad", low=0.0,
                                   high=1.5)
    roll_limit_rad: float = param(0.35, "largest |roll| accepted (two-axis commands)",
                                  unit="rad", low=0.0, high=1.5)
    damping: float = param(1e-6, "damping lambda of the least-squares step", low=0.0, high=1.0)
    iterations: int = param(20, "most DLS iterations per solve", low=1, high=1000, integer=True)
    tolerance: float = param(1e-9, "stop iterating below this task error", low=0.0, high=1.0)
    stall_ratio: float = param(1e-6, "stop iterating when an iteration lowers the squared task "
                               "error by less than this fraction of it (a target met only in "
                               "the least-squares sense: 5 joints for 6 task coordinates)",
                               low=0.0, high=1.0)
    position_weight: float = param(1.0, "weight of the position error", unit="1/m", low=0.0,
                                   high=1e6)
    orientation_weight: float = param(1.0, "weight of the orientation error", unit="1/rad",
                                      low=0.0, high=1e6)
    reach_tolerance_m: float = param(0.002, "largest position error of a reachable target "
                                     "(orientation: this over 0.1 m)", unit="m", low=0.0,
                                     high=1.0)
    velocity_limit_scale: float = param(1.0, "scale on the URDF velocity limits", low=0.01,
                                        high=1.0)


class ForearmIk:
    """DLS inverse kinematics of the forearm tilt for the URDF at ``urdf_path``."""

    def __init__(self, urdf_path: str | Path, config: IkConfig, joint_names: tuple[str, ...],
                 q_initial: np.ndarray):
        self.config = config
        self.model = pin.buildModelFromUrdf(str(urdf_path))
        self.data = self.model.createData()
        self.joint_names = tuple(joint_names)
        # index of each of joint_names in pinocchio's configuration vector
        self.q_index = np.array([self.model.idx_qs[self.model.getJointId(n)] for n in joint_names])
        missing = [n for n in joint_names if not self.model.existJointName(n)]
        if missing:
            raise ValueError(f"joints {missing} are not in {urdf_path}")
        self.active = np.array([joint_names.index(n) for n in ACTIVE_JOINTS])
        self.v_index = np.array([self.model.idx_vs[self.model.getJointId(n)] for n in ACTIVE_JOINTS])
        self.lower = self.model.lowerPositionLimit[self.q_index]
        self.upper = self.model.upperPositionLimit[self.q_index]
        self.max_velocity = self.model.velocityLimit[self.q_index] * config.velocity_limit_scale
        self.frame = self.model.getFrameId(TASK_FRAME)
        self.q_initial = np.asarray(q_initial, dtype=float).copy()
        p, R = self.forward(self.q_initial)
        self.reference_position = p
        self.reference_rotation = R
        self._w = np.array([config.position_weight] * 3 + [config.orientation_weight] * 3)
        # the active joints' Jacobian columns: a slice where they are contiguous (no copy)
        first = int(self.v_index[0])
        contiguous = np.array_equal(self.v_index, np.arange(first, first + len(self.v_index)))
        self._v_columns = slice(first, first + len(self.v_index)) if contiguous else self.v_index
        self._damping = config.damping * np.eye(len(self.active))
        self._full_q = pin.neutral(self.model)  # reused: the joints not commanded stay neutral
        self._last_key: tuple | None = None  # the last successful solve's inputs and result
        self._last_q: np.ndarray | None = None

    def _pin_q(self, q: np.ndarray) -> np.ndarray:
        full = pin.neutral(self.model)
        full[self.q_index] = q
        return full

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position and rotation of the task frame in the world for joint vector ``q``."""
        pin.framesForwardKinematics(self.model, self.data, self._pin_q(q))
        placement = self.data.oMf[self.frame]
        return placement.translation.copy(), placement.rotation.copy()

    def frame_pose(self, q: np.ndarray, frame: str) -> tuple[np.ndarray, np.ndarray]:
        pin.framesForwardKinematics(self.model, self.data, self._pin_q(q))
        placement = self.data.oMf[self.model.getFrameId(frame)]
        return placement.translation.copy(), placement.rotation.copy()

    def target_rotation(self, alpha_rad: float, roll_rad: float | None = None) -> np.ndarray:
        c, s = math.cos(-alpha_rad), math.sin(-alpha_rad)
        pitch = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        if roll_rad is None:
            return pitch @ self.reference_rotation
        c, s = math.cos(roll_rad), math.sin(roll_rad)
        roll = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        return pitch @ self.reference_rotation @ roll

    def tilt(self, q: np.ndarray) -> float:
        """alpha of joint vector ``q``: the forearm x axis' elevation above the horizontal."""
        _, R = self.forward(q)
        return math.asin(max(-1.0, min(1.0, R[2, 0])))

    def roll(self, q: np.ndarray) -> float:
        """beta of joint vector ``q``: the forearm's roll about its x axis, relative to the
        reference orientation with the pitch taken out."""
        _, R = self.forward(q)
        relative = self.target_rotation(self.tilt(q)).T @ R  # R_x(beta) when only pitch + roll
        return math.atan2(relative[2, 1], relative[1, 1])

    def solve(self, alpha_rad: float, q_previous: np.ndarray, dt_s: float,
              position: np.ndarray | None = None, roll_rad: float | None = None) -> np.ndarray:
        """Joint command for tilt ``alpha_rad`` (and roll ``roll_rad``, and task-frame
        ``position``), starting from and velocity-limited against ``q_previous`` over ``dt_s``.
        Raises IkError if unreachable."""
        cfg = self.config
        key = (alpha_rad, roll_rad, dt_s,
               None if position is None else tuple(np.asarray(position, float)),
               np.asarray(q_previous, dtype=float).tobytes())
        if key == self._last_key:  # the same question as last time: the same answer (held input)
            return self._last_q.copy()
        if not math.isfinite(alpha_rad) or abs(alpha_rad) > cfg.alpha_limit_rad:
            raise IkError("position[0]", f"alpha {alpha_rad} rad is not finite or beyond "
                                         f"+-{cfg.alpha_limit_rad} rad")
        if roll_rad is not None and not (math.isfinite(roll_rad)
                                         and abs(roll_rad) <= cfg.roll_limit_rad):
            raise IkError("position[1]", f"roll {roll_rad} rad is not finite or beyond "
                                         f"+-{cfg.roll_limit_rad} rad")
        p_ref = self.reference_position if position is None else np.asarray(position, float)
        if not np.all(np.isfinite(p_ref)):
            raise IkError("pose.position", "is not finite")
        R_des = self.target_rotation(alpha_rad, roll_rad)
        q = np.array(q_previous, dtype=float)
        # one kinematics pass per iteration gives both the error and the Jacobian at q
        err, J = self._error_and_jacobian(q, p_ref, R_des)
        with np.errstate(over="ignore", invalid="ignore"):  # a huge target: NaN, refused below
            for _ in range(cfg.iterations):
                size = float(err @ err)
                if size < cfg.tolerance**2:
                    break
                JtW = J.T * self._w
                q[self.active] += _solve_spd(JtW @ J + self._damping, JtW @ err)
                np.clip(q, self.lower, self.upper, out=q)
                err, J = self._error_and_jacobian(q, p_ref, R_des)
                if size - float(err @ err) < cfg.stall_ratio * size:
                    break  # at the least-squares optimum: more iterations change nothing
        position_error = float(np.linalg.norm(err[:3]))
        rotation_error = float(np.linalg.norm(err[3:]))
        # written so that NaN fails (a huge target overflows the iteration to NaN)
        if not (np.all(np.isfinite(q)) and position_error <= cfg.reach_tolerance_m
                and rotation_error * 0.1 <= cfg.reach_tolerance_m):
            raise IkError("pose.position" if position is not None else "position[0]",
                          f"target out of reach (position error {position_error:.4f} m, "
                          f"orientation error {rotation_error:.4f} rad)")
        step = np.clip(q - q_previous, -self.max_velocity * dt_s, self.max_velocity * dt_s)
        q_out = np.clip(np.asarray(q_previous) + step, self.lower, self.upper)
        self._last_key, self._last_q = key, q_out.copy()
        return q_out

    def _error_and_jacobian(self, q, p_ref, R_des) -> tuple[np.ndarray, np.ndarray]:
        """The task error and the task frame's Jacobian (active joints) at ``q``, from one
        forward-kinematics pass."""
        self._full_q[self.q_index] = q
        pin.computeJointJacobians(self.model, self.data, self._full_q)
        placement = pin.updateFramePlacement(self.model, self.data, self.frame)
        err = np.empty(6)
        np.subtract(p_ref, placement.translation, out=err[:3])
        err[3:] = pin.log3(np.dot(R_des, placement.rotation.T))
        J = pin.getFrameJacobian(self.model, self.data, self.frame, pin.LOCAL_WORLD_ALIGNED)
        return err, J[:, self._v_columns]


def _solve_spd(H: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``H x = b`` for the damped normal equations (symmetric positive definite by
    construction) by Cholesky, LAPACK called directly: a fifth of numpy's general solve's
    time at 5 x 5 (its checks dominate); LU where H is singular (no damping, a singular
    Jacobian), which raises as before."""
    _, x, info = _dposv(H, b)
    return x if info == 0 else np.linalg.solve(H, b)


@dataclass
class StaleCommandConfig:
    """What the IK does when its tilt commands stop (as MoveIt Servo halts on a stale command)."""

    timeout_s: float = param(0.0, "a tilt command whose stamp is older than this (node clock) "
                             "is stale: the forearm is levelled at level_rate_rad_s until a "
                             "fresh one comes; 0 = off (lockstep runs wait for every command)",
                             unit="s", low=0.0, high=60.0)
    level_rate_rad_s: float = param(0.5, "rate of the tilt towards level while stale",
                                    unit="rad/s", low=0.0, high=10.0)
    check_period_s: float = param(0.01, "how often staleness is checked (node clock)", unit="s",
                                  low=1e-3, high=1.0)


@dataclass
class ForearmCommanderConfig:
    """The ``forearm_ik`` node's parameters."""

    ik: IkConfig = field(default_factory=IkConfig)
    stale: StaleCommandConfig = field(default_factory=StaleCommandConfig)
    initial_positions_rad: list[float] = param(
        [-0.7, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0], "joint positions the arm starts from (the "
        "simulator's sim.world.arm.initial_positions_rad); their forearm pose is the reference",
        unit="rad", low=-math.pi, high=math.pi)
    command_period_s: float = param(1.0 / 300.0, "time between tilt messages, for the "
                                    "velocity limit", unit="s", low=1e-4, high=1.0)
    urdf_file: str = param("", "robot URDF ('' = the simulated arm's, from the package share)")
    # a built-in reference motion (Fig. 9), evaluated at each tilt message's stamp so lockstep
    # runs stay deterministic; a forearm/reference message overrides it
    trajectory: ReferenceTrajectoryConfig = field(default_factory=ReferenceTrajectoryConfig)

    def check(self):
        if len(self.initial_positions_rad) != len(ARM_JOINT_NAMES):
            raise ConfigError("initial_positions_rad", self.initial_positions_rad,
                              f"{len(ARM_JOINT_NAMES)} values ({', '.join(ARM_JOINT_NAMES)})")


class ForearmCommander:
    """Tilt commands -> joint commands, holding the last valid command: what the ``forearm_ik``
    node and the in-process loop run.

    The elbow point's target is, in this order: the last accepted explicit reference
    (:meth:`set_reference`), the built-in trajectory at the command's stamp, the start pose.
    """

    def __init__(self, config: ForearmCommanderConfig):
        self.config = config
        q0 = np.array(config.initial_positions_rad, dtype=float)
        self.ik = ForearmIk(config.urdf_file or arm_urdf_path(), config.ik, ARM_JOINT_NAMES, q0)
        outside = np.flatnonzero((q0 < self.ik.lower) | (q0 > self.ik.upper))
        if outside.size:
            i = int(outside[0])
            raise ConfigError(f"initial_positions_rad[{i}]", float(q0[i]),
                              f"[{self.ik.lower[i]:g}, {self.ik.upper[i]:g}] rad")
        self.reset()

    def reset(self) -> None:
        self.q = np.array(self.config.initial_positions_rad, dtype=float)
        self.reference: np.ndarray | None = None
        self.last_stamp_s: float | None = None  # of the last valid tilt command
        self._stale_from: tuple[float, float] | None = None  # (tilt, time) when it went stale
        self._last_level_s: float | None = None

    def is_stale(self, now_s: float) -> bool:
        """No valid tilt command for longer than ``stale.timeout_s`` (never before the first)."""
        timeout = self.config.stale.timeout_s
        return timeout > 0.0 and self.last_stamp_s is not None and \
            now_s - self.last_stamp_s > timeout

    def level(self, now_s: float) -> np.ndarray:
        """The safe behaviour on a stale command at ``now_s``: the tilt goes to level at
        ``stale.level_rate_rad_s`` from where the last command left the forearm, counted from
        when the command went stale, ``alpha(t) = alpha_0 - sign(alpha_0) min(|alpha_0|,
        rate (t - t_stale))`` (so the result depends on the time, not on how often it is asked),
        within the joint velocity limits since the previous call."""
        cfg = self.config.stale
        start = self.last_stamp_s + cfg.timeout_s
        if self._stale_from is None:  # the first step of this stale spell
            self._stale_from = (self.ik.tilt(self.q), start)
        tilt0, _ = self._stale_from
        done = min(abs(tilt0), cfg.level_rate_rad_s * max(now_s - start, 0.0))
        dt = max(now_s - (self._last_level_s or start), 1e-6)
        self._last_level_s = now_s
        self.q = self.ik.solve(tilt0 - math.copysign(done, tilt0), self.q, dt, self.reference)
        return self.q

    def set_reference(self, position: np.ndarray) -> None:
        """A new elbow-point target [m] (base frame); IkError if not finite or not reachable
        with the forearm level (the previous reference is kept)."""
        position = np.asarray(position, dtype=float)
        if not np.all(np.isfinite(position)):
            raise IkError("pose.position", "is not finite")
        self.ik.solve(0.0, self.q, math.inf, position)
        self.reference = position

    def command(self, alpha_rad: float, stamp_s: float,
                roll_rad: float | None = None) -> np.ndarray:
        """The joint command for tilt ``alpha_rad`` (and roll ``roll_rad``) at ``stamp_s``; on
        IkError (not finite, beyond the limit, out of reach) the last valid command is kept and
        the error raised."""
        reference = self.reference
        if reference is None and self.config.trajectory.active:
            reference = self.ik.reference_position + reference_offset(self.config.trajectory,
                                                                      stamp_s)
        self.q = self.ik.solve(alpha_rad, self.q, self.config.command_period_s, reference,
                               roll_rad)
        self.last_stamp_s = float(stamp_s)
        self._stale_from = self._last_level_s = None  # a fresh command ends a stale spell
        return self.q

    def answer(self, alpha_rad: float, stamp_s: float,
               roll_rad: float | None = None) -> CommandAnswer:
        """The node's rule for one tilt command: the new joint command, or for one that is
        rejected (not finite, beyond the limit, out of reach) the last valid one again."""
        try:
            return CommandAnswer(self.command(alpha_rad, stamp_s, roll_rad))
        except InputError as exc:
            return CommandAnswer(self.q, Rejection(exc, LAST_VALID_REPEATED))
