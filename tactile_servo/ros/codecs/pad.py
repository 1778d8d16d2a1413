"""Codecs of paper 001's topics: the pad's velocity command, its contact ground truth and the
Jacobian servo's status (:data:`JACOBIAN_STATUS`, a
:class:`~tactile_servo.ros.codecs.common.NumericRecord`)."""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped, WrenchStamped
from std_msgs.msg import Float64MultiArray

from tactile_servo.core.errors import InputError
from tactile_servo.core.pad.jacobian_servo import NO_UPDATE, ServoStatus
from tactile_servo.core.pad.tactile_jacobian import UpdateStatus
from tactile_servo.ros.codecs.common import (WORLD_FRAME_ID, NumericRecord, from_time,
                                             status_values)

__all__ = ["PAD_FRAME_ID", "JACOBIAN_STATUS", "twist_message", "read_pad_twist",
           "pad_contact_message", "jacobian_status_message", "read_jacobian_status"]

PAD_FRAME_ID = "pad_face"  # the pad's sensing face
# the servo's state per image: status and update are indices in the listed values
JACOBIAN_STATUS = NumericRecord(
    ("status", "step", "steps_total", "ncc", "condition", "update", "update_norm", "velocity_y",
     "velocity_z", "velocity_roll", "travel_error", "contact_force", "recoveries"),
    enums={"status": tuple(s.value for s in ServoStatus),
           "update": (NO_UPDATE, *(u.value for u in UpdateStatus))},
    ints=("step", "steps_total", "recoveries"))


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


def jacobian_status_message(stamp: Time, values: dict) -> Float64MultiArray:
    """``controller/jacobian_status``: :data:`JACOBIAN_STATUS` for one image (``values``: the
    output's ``status_values``)."""
    return JACOBIAN_STATUS.message(from_time(stamp), values)


def read_jacobian_status(msg) -> dict:
    """The reader of :func:`jacobian_status_message`, ``"t"`` its stamp; also of the
    diagnostic_msgs/DiagnosticArray of bags recorded before it (velocity as one text)."""
    if isinstance(msg, Float64MultiArray):
        return JACOBIAN_STATUS.read(msg)
    text = status_values(msg.status[0])
    for name, v in zip(("velocity_y", "velocity_z", "velocity_roll"),
                       text.get("velocity", "nan,nan,nan").split(",")):
        text[name] = v
    return {**JACOBIAN_STATUS.read_text(text), "t": from_time(msg.header.stamp)}
