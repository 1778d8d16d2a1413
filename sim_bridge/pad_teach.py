"""Paper 001's procedure on the simulated pad, in one process (no ROS; work in progress, issue
10: the experiment runner and the nodes come next):

* :func:`teach`: the pad moves along the object at a set depth and speed; every frame becomes a
  desired step of the :class:`~tactile_servo.core.jacobian_servo.Demonstration` (the measured
  stage positions kept as the taught poses, for evaluation only);
* :func:`probe_jacobian`: small probe motions in the starting region and eq. (20), along y only
  (the paper) or along all three DoF;
* :func:`follow`: the servo against the simulator, frame by frame: the servo's velocity is
  integrated into the stages' position command (this robot's joints are its pose).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim_bridge.pad_sim import PadFrame, PadSimulation
from tactile_servo.core.config import param
from tactile_servo.core.jacobian_servo import (Demonstration, JacobianServo, PadServoOutput,
                                               ServoStatus)
from tactile_servo.core.tactile_jacobian import initial_jacobian

__all__ = ["TeachConfig", "ProbeConfig", "teach", "probe_jacobian", "follow", "FollowResult"]


@dataclass
class TeachConfig:
    start_y_m: float = param(0.0, "where the taught path begins along the object", unit="m",
                             low=-0.02, high=0.2)
    end_y_m: float = param(0.157, "where it ends (0.157 m at 10 mm/s and 100 Hz: 1571 steps, "
                           "the paper's object 1 had 1567)", unit="m", low=-0.02, high=0.2)
    depth_m: float = param(-0.008, "the z stage's position while teaching (the beads' tops are "
                           "at -7 mm: 1 mm into the elastomer)", unit="m", low=-0.015, high=0.03)
    speed_m_s: float = param(0.01, "teaching speed along y", unit="m/s", low=1e-4, high=0.05)
    approach_frames: int = param(50, "frames to settle at the start before the first step",
                                 low=1, high=10000, integer=True)


@dataclass
class ProbeConfig:
    dofs: str = param("y", "probe along y only (the paper) or along all three DoF",
                      choices=("y", "all"))
    y_steps_m: list[float] = param([0.0005, -0.0005, 0.001, -0.001], "probe moves along y",
                                   unit="m", low=-0.01, high=0.01)
    z_steps_m: list[float] = param([0.0003, -0.0003], "probe moves along z (dofs: all)",
                                   unit="m", low=-0.005, high=0.005)
    roll_steps_rad: list[float] = param([0.01, -0.01], "probe rotations (dofs: all)",
                                        unit="rad", low=-0.2, high=0.2)
    settle_frames: int = param(30, "frames to settle at each probe pose", low=1, high=10000,
                               integer=True)


def _hold(sim: PadSimulation, pose, frames: int) -> PadFrame:
    sim.set_joint_command(np.asarray(pose, dtype=float))
    for _ in range(frames):
        frame = sim.step_frame()
    return frame


def _approach(sim: PadSimulation, y: float, depth: float, frames: int) -> PadFrame:
    _hold(sim, [y, 0.0, 0.0], 20)  # above the object first, then down
    return _hold(sim, [y, depth, 0.0], frames)


def teach(sim: PadSimulation, cfg: TeachConfig, source: str) -> Demonstration:
    _approach(sim, cfg.start_y_m, cfg.depth_m, cfg.approach_frames)
    images, poses = [], []
    y, step = cfg.start_y_m, cfg.speed_m_s * sim.frame_period_s
    while y < cfg.end_y_m - 1e-12:
        y = min(y + step, cfg.end_y_m)
        frame = _hold(sim, [y, cfg.depth_m, 0.0], 1)
        images.append(frame.image_kpa)
        poses.append(frame.joint_positions)
    return Demonstration(np.array(images), 1.0 / sim.frame_period_s, source, np.array(poses))


def probe_jacobian(sim: PadSimulation, teach_cfg: TeachConfig, cfg: ProbeConfig) -> np.ndarray:
    """Eq. (13)-(20) at the teach run's start pose: for DoF not probed (``dofs: y``) the
    columns are those of the least-squares fit of the y probes alone, i.e. zero."""
    base_pose = np.array([teach_cfg.start_y_m, teach_cfg.depth_m, 0.0])
    base = _approach(sim, teach_cfg.start_y_m, teach_cfg.depth_m, teach_cfg.approach_frames)
    moves = [np.array([d, 0.0, 0.0]) for d in cfg.y_steps_m]
    if cfg.dofs == "all":
        moves += [np.array([0.0, d, 0.0]) for d in cfg.z_steps_m]
        moves += [np.array([0.0, 0.0, d]) for d in cfg.roll_steps_rad]
    dr, dp = [], []
    for move in moves:
        frame = _hold(sim, base_pose + move, cfg.settle_frames)
        dr.append(frame.joint_positions - base.joint_positions)  # what the stages really did
        dp.append((frame.image_kpa - base.image_kpa).ravel())
        base = _hold(sim, base_pose, cfg.settle_frames)
    if cfg.dofs == "y":
        J_y = initial_jacobian(np.array(dr)[:, :1], np.array(dp))
        return np.column_stack([J_y, np.zeros((J_y.shape[0], 2))])
    return initial_jacobian(np.array(dr), np.array(dp))


@dataclass
class FollowResult:
    outputs: list[PadServoOutput] = field(default_factory=list)
    frames: list[PadFrame] = field(default_factory=list)

    @property
    def last(self) -> PadServoOutput:
        return self.outputs[-1]


def follow(sim: PadSimulation, servo: JacobianServo, start_pose, max_time_s: float,
           approach_frames: int = 50) -> FollowResult:
    """Run the servo from ``start_pose`` until it completes, fails or ``max_time_s`` passes."""
    pose = np.asarray(start_pose, dtype=float).copy()
    _approach(sim, pose[0], pose[1], approach_frames)
    result = FollowResult()
    t0 = sim.time_s
    while sim.time_s - t0 < max_time_s:
        frame = sim.step_frame()
        out = servo.update(frame.stamp_s, frame.image_kpa)
        result.outputs.append(out)
        result.frames.append(frame)
        if out.status in (ServoStatus.COMPLETE, ServoStatus.FAILED):
            break
        pose = np.clip(pose + out.velocity * sim.frame_period_s, sim.joint_lower,
                       sim.joint_upper)
        sim.set_joint_command(pose)
    return result
