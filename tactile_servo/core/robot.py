"""Facts about the simulated arm shared by the simulator and the controllers (no ROS, no PyBullet).

The URDF lives with the simulator (``sim_bridge/urdf``); pinocchio loads the same file.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["ARM_JOINT_NAMES", "arm_urdf_path"]

ARM_JOINT_NAMES = ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow", "forearm_roll",
                   "wrist_pitch", "wrist_yaw")


def arm_urdf_path() -> Path:
    """The arm's URDF (package data of ``sim_bridge``; reading it imports no simulator)."""
    return Path(str(resources.files("sim_bridge") / "urdf" / "trx_arm.urdf"))
