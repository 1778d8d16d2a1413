"""Codecs of paper 001's topics: the pad's velocity command, its contact ground truth and the
Jacobian servo's status."""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, WrenchStamped

from tactile_servo.core.errors import InputError
from tactile_servo.ros.codecs.common import WORLD_FRAME_ID, status_array

__all__ = ["PAD_FRAME_ID", "twist_message", "read_pad_twist", "pad_contact_message",
           "jacobian_status_message"]

PAD_FRAME_ID = "pad_face"  # the pad's sensing face


def twist_message(stamp: Time, velocity) -> TwistStamped:
    """``pad/cmd_twist``: the pad velocity (y, z [m/s], roll [rad/s]) as ``linear.y``,
    ``linear.z``, ``angular.x`` of a TwistStamped in ``world``."""
    msg = TwistStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = WORLD_FRAME_ID
    msg.twist.linear.y, msg.twist.linear.z, msg.twist.angular.x = (float(v) for v in velocity)
    return msg


def read_pad_twist(msg: TwistStamped) -> np.ndarray:
    """(y_dot, z_dot, roll_dot) of a pad twist; InputError names a field this robot cannot
    follow (another frame, a motion it does not have, a value that is not finite)."""
    if msg.header.frame_id not in ("", WORLD_FRAME_ID):
        raise InputError("header.frame_id", f"'{msg.header.frame_id}' is not '{WORLD_FRAME_ID}'")
    t = msg.twist
    for name, value in (("twist.linear.x", t.linear.x), ("twist.angular.y", t.angular.y),
                        ("twist.angular.z", t.angular.z)):
        if value != 0.0:
            raise InputError(name, f"is {value}: the pad robot moves along y, z and rolls "
                                   f"about x only")
    v = np.array([t.linear.y, t.linear.z, t.angular.x])
    for name, value in zip(("twist.linear.y", "twist.linear.z", "twist.angular.x"), v):
        if not math.isfinite(value):
            raise InputError(name, f"{value} is not finite")
    return v


def pad_contact_message(stamp: Time, force_n: float) -> WrenchStamped:
    """``sim/pad_contact``, for evaluation only: ``wrench.force.z`` = the total contact force
    between pad and object [N], in ``pad_face``."""
    contact = WrenchStamped()
    contact.header.stamp = stamp
    contact.header.frame_id = PAD_FRAME_ID
    contact.wrench.force.z = force_n
    return contact


def jacobian_status_message(stamp: Time, level: int, status: str,
                            values: dict[str, str]) -> DiagnosticArray:
    """``controller/jacobian_status``: the servo's state for one image."""
    return status_array(stamp, "jacobian_servo: step", "jacobian_servo", level, status, values)
