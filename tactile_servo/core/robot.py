"""Facts about the simulated arm shared by the simulator and the controllers (no ROS, no PyBullet).

The URDF is installed to ``share/tactile_servo/urdf/`` (found through the ament index, see
:mod:`tactile_servo.paths`); PyBullet and pinocchio load the same file.
"""
from __future__ import annotations

from pathlib import Path

from tactile_servo.paths import share_dir

__all__ = ["ARM_JOINT_NAMES", "arm_urdf_path"]

ARM_JOINT_NAMES = ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow", "forearm_roll",
                   "wrist_pitch", "wrist_yaw")


def arm_urdf_path() -> Path:
    """The arm's URDF, ``share/tactile_servo/urdf/trx_arm.urdf``."""
    return share_dir("urdf") / "trx_arm.urdf"
