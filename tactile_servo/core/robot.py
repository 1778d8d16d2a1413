"""Facts about the simulated robots (the arm of paper 000, the pad robot of paper 001) shared by the simulator and the controllers (no ROS, no PyBullet).

The URDF is installed to ``share/tactile_servo/urdf/`` (found through the ament index, see
:mod:`tactile_servo.paths`); PyBullet and pinocchio load the same file.
"""
from __future__ import annotations

from pathlib import Path

from tactile_servo.paths import share_dir

__all__ = ["urdf_path", "ARM_JOINT_NAMES", "arm_urdf_path", "PAD_JOINT_NAMES", "PAD_FACE_FRAME",
           "pad_urdf_path"]

ARM_JOINT_NAMES = ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow", "forearm_roll",
                   "wrist_pitch", "wrist_yaw")


def urdf_path(name: str | Path) -> Path:
    """An absolute path as is; a file name in the installed ``share/tactile_servo/urdf/``."""
    path = Path(name)
    return path if path.is_absolute() else share_dir("urdf") / path


def arm_urdf_path() -> Path:
    """The arm's URDF, ``share/tactile_servo/urdf/trx_arm.urdf``."""
    return urdf_path("trx_arm.urdf")


# paper 001's robot (Fig. 6): y and z stages [m], roll about x [rad]
PAD_JOINT_NAMES = ("pad_y", "pad_z", "pad_roll")
PAD_FACE_FRAME = "pad_face"  # the pad's sensing face: its pose is the one the servo moves


def pad_urdf_path() -> Path:
    """The pad robot's URDF, ``share/tactile_servo/urdf/pad_robot.urdf``."""
    return urdf_path("pad_robot.urdf")
