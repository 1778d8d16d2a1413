"""Paper 001's initial Jacobian on the simulated pad (eq. 13-20), no ROS.

``tactile-servo probe-jacobian`` runs :func:`probe_jacobian`: the pad is put at the starting
region's pose, then moved by small probe motions, each followed by a return to that pose; the
image changes ``dp_k`` and the pose changes ``dr_k`` the stages really made (the face's pose by
forward kinematics of the measured joints) give ``J_t^T = R^+ P`` (eq. 20). Along y only (the
paper's probes; the z and roll columns are then zero) or along all three DoF. The result is
taken once and reused for every object that shares the starting region.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field

import numpy as np

from sim_bridge.pad.simulation import PadFrame, PadSimulation, PadSimulationConfig
from tactile_servo.core.config import param
from tactile_servo.core.pad.pad_ik import PadIk, PadIkConfig
from tactile_servo.core.pad.tactile_jacobian import JacobianFile, initial_jacobian
from tactile_servo.core.robot import pad_urdf_path

__all__ = ["ProbeConfig", "probe_jacobian", "add_arguments", "main"]


@dataclass
class ProbeConfig:
    dofs: str = param("all", "probe along y only (the paper) or along all three DoF (the "
                      "default: with y only the servo cannot correct depth or roll, and it "
                      "fails within 150 steps, docs/jacobian_servo.md)", choices=("y", "all"))
    base_pose: list[float] = param([0.0, -0.008, 0.0], "joint positions (y, z [m], roll "
                                   "[rad]) of the starting region's pose: the teach run's start "
                                   "at depth")
    y_steps_m: list[float] = param([0.0005, -0.0005, 0.001, -0.001], "probe moves along y",
                                   unit="m", low=-0.01, high=0.01)
    z_steps_m: list[float] = param([0.0003, -0.0003], "probe moves along z (dofs: all)",
                                   unit="m", low=-0.005, high=0.005)
    roll_steps_rad: list[float] = param([0.01, -0.01], "probe rotations (dofs: all)",
                                        unit="rad", low=-0.2, high=0.2)
    settle_frames: int = param(30, "frames to settle at each probe pose", low=1, high=10000,
                               integer=True)
    approach_frames: int = param(50, "frames to settle at the base pose first", low=1,
                                 high=10000, integer=True)
    sim: PadSimulationConfig = field(default_factory=PadSimulationConfig)


def _hold(sim: PadSimulation, pose, frames: int) -> PadFrame:
    sim.set_joint_command(np.asarray(pose, dtype=float))
    for _ in range(frames):
        frame = sim.step_frame()
    return frame


def probe_jacobian(cfg: ProbeConfig) -> JacobianFile:
    """Eq. (13)-(20) at ``cfg.base_pose`` on the object of ``cfg.sim``."""
    ik = PadIk(pad_urdf_path(), PadIkConfig())
    base_q = np.asarray(cfg.base_pose, dtype=float)
    moves = [np.array([d, 0.0, 0.0]) for d in cfg.y_steps_m]
    if cfg.dofs == "all":
        moves += [np.array([0.0, d, 0.0]) for d in cfg.z_steps_m]
        moves += [np.array([0.0, 0.0, d]) for d in cfg.roll_steps_rad]
    sim = PadSimulation(cfg.sim)
    try:
        _hold(sim, [base_q[0], 0.0, 0.0], 20)  # above the object first, then down
        base = _hold(sim, base_q, cfg.approach_frames)
        dr, dp = [], []
        for move in moves:
            frame = _hold(sim, base_q + move, cfg.settle_frames)
            dr.append(ik.pose(frame.joint_positions) - ik.pose(base.joint_positions))
            dp.append((frame.image_kpa - base.image_kpa).astype(float).ravel())
            base = _hold(sim, base_q, cfg.settle_frames)
    finally:
        sim.close()
    source = (f"probe-jacobian: {len(moves)} probes ({cfg.dofs}) at joints "
              f"{[round(v, 6) for v in cfg.base_pose]} on {cfg.sim.world.object_file}, seed "
              f"{cfg.sim.seed}")
    if cfg.dofs == "y":
        J_y = initial_jacobian(np.array(dr)[:, :1], np.array(dp))
        return JacobianFile(np.column_stack([J_y, np.zeros((J_y.shape[0], 2))]), "y", source)
    return JacobianFile(initial_jacobian(np.array(dr), np.array(dp)), "all", source)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--dofs", choices=("y", "all"), default="all",
                        help="probe along y only (the paper) or all three DoF (default)")
    parser.add_argument("--object", default="objects/object1.yaml",
                        help="object file (relative: config/); its starting region is probed")
    parser.add_argument("--out", required=True, help="the .npz to write")


def main(args: argparse.Namespace) -> int:
    cfg = ProbeConfig(dofs=args.dofs)
    cfg.sim.world.object_file = args.object
    result = probe_jacobian(cfg)
    result.save(args.out)
    norms = np.linalg.norm(result.J, axis=0)
    print(f"wrote {args.out}: {result.J.shape[0]} tactels x 3 DoF, column norms y "
          f"{norms[0]:.4g} kPa/m, z {norms[1]:.4g} kPa/m, roll {norms[2]:.4g} kPa/rad; "
          f"{result.source}")
    return 0
