"""Codecs of paper 000's topics: features, contact, ground truth, tilt, the DDMPC's status and
plans.

``tactile/features`` (nav_msgs/Odometry), in standard fields:

* ``header.frame_id`` ``forearm_skin`` (the frame c is measured in), ``child_frame_id``
  ``tactile_contact`` (the frame whose pose this is: the contact);
* ``pose.pose.position.x`` = c [m], ``.y`` = the centre of pressure across [m];
* ``twist.twist.linear.x`` = c_dot [m/s], ``.y`` = the velocity across [m/s] (two-dimensional
  features only, 0 otherwise);
* contact: in contact, both covariances are all zeros (unknown); without contact nothing is
  measured, so the variance of c and of c_dot is infinite: ``pose.covariance[0]`` and
  ``twist.covariance[0]`` are +inf (what any Odometry consumer reads as "no information"), c
  holds the last contact's value, c_dot is 0. Bags recorded before this encoding marked no contact
  with -1 there; the reader takes both;
* ``header.stamp``: the effective sample time of the contact region (>= the frame's stamp).

``tactile/contact_info`` and ``controller/ddmpc_status`` are numeric records
(:class:`~tactile_servo.ros.codecs.common.NumericRecord`: std_msgs/Float64MultiArray, its one
dimension labelled with the element names): :data:`CONTACT_INFO` and :data:`DDMPC_STATUS`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tactile_servo.core.bottle.ddmpc import StepStatus
from tactile_servo.core.bottle.features import TactileFeatures
from tactile_servo.core.errors import InputError
from tactile_servo.ros.codecs.common import (WORLD_FRAME_ID, NumericRecord, from_time,
                                             status_values, to_time)

__all__ = ["SKIN_FRAME_ID", "CONTACT_FRAME_ID", "BOTTLE_CONTACT_FRAME_ID", "TILT_JOINT",
           "ROLL_JOINT",
           "CONTACT_INFO", "DDMPC_STATUS", "features_message", "read_features_message",
           "contact_info_message", "truth_message", "ContactTruthMessage", "read_truth_message",
           "tilt_message", "read_tilt_message", "ddmpc_status_message", "read_ddmpc_status",
           "PredictionMessages", "read_impulse_message", "MAX_IMPULSE_N_S"]

SKIN_FRAME_ID = "forearm_skin"  # the skin frame: c is measured along its x
CONTACT_FRAME_ID = "tactile_contact"  # the contact, as the features measure it
BOTTLE_CONTACT_FRAME_ID = "bottle_contact"  # the contact, as the simulator knows it
TILT_JOINT = "forearm_tilt"  # the controllers' virtual joint: the forearm's pitch
ROLL_JOINT = "forearm_roll_tilt"  # a two-axis controller's second: its roll about its axis
NO_CONTACT_VARIANCE = math.inf  # covariance[0] without contact: nothing is known of c
OLD_NO_CONTACT = -1.0  # what bags recorded before the numeric encoding carry there instead
# the contact's size, with the features of the same frame (same stamp)
CONTACT_INFO = NumericRecord(("normal_force_n", "contact_area_m2", "region_tactels",
                              "in_contact"), enums={}, bools=("in_contact",),
                             ints=("region_tactels",))
# the DDMPC's step at a control instant: status is the index in StepStatus's values
DDMPC_STATUS = NumericRecord(
    ("status", "ok", "iterations", "solve_time_ms", "max_abs_sigma", "slack_ratio", "alpha_rad",
     "data_swaps"), enums={"status": tuple(s.value for s in StepStatus)}, bools=("ok",),
    ints=("iterations", "data_swaps"))
MAX_IMPULSE_N_S = 10.0  # the largest push component the simulator takes


def features_message(f: TactileFeatures) -> Odometry:
    """``tactile/features`` for one frame's features (fields: module docstring)."""
    out = Odometry()
    out.header.stamp = to_time(f.stamp_s)
    out.header.frame_id = SKIN_FRAME_ID
    out.child_frame_id = CONTACT_FRAME_ID
    out.pose.pose.position.x = f.position_m
    out.pose.pose.position.y = f.lateral_m
    out.pose.pose.orientation.w = 1.0
    out.twist.twist.linear.x = f.velocity_m_s
    out.twist.twist.linear.y = f.lateral_velocity_m_s
    if not f.in_contact:
        out.pose.covariance[0] = NO_CONTACT_VARIANCE
        out.twist.covariance[0] = NO_CONTACT_VARIANCE
    return out


def contact_info_message(f: TactileFeatures) -> Float64MultiArray:
    """``tactile/contact_info``: :data:`CONTACT_INFO` of one frame's contact, stamped as its
    features."""
    return CONTACT_INFO.message(f.stamp_s, {
        "normal_force_n": f.force_n, "contact_area_m2": f.area_m2,
        "region_tactels": f.region_tactels, "in_contact": f.in_contact})


def read_features_message(msg: Odometry) -> TactileFeatures:
    """The reader of :func:`features_message` (live and from bags): the record as the message
    carries it (force, area and tactels are on ``tactile/contact_info``; the values are not yet
    checked: see :class:`~tactile_servo.core.bottle.servo.FeatureGate`)."""
    no_contact = msg.pose.covariance[0]
    in_contact = not (no_contact == NO_CONTACT_VARIANCE or no_contact == OLD_NO_CONTACT)
    p, v = msg.pose.pose.position, msg.twist.twist.linear
    return TactileFeatures(from_time(msg.header.stamp), in_contact, p.x, p.y, v.x,
                           lateral_velocity_m_s=v.y)


def truth_message(stamp: Time, position_m: float, lateral_m: float, gap_m: float,
                  velocity_m_s: float, lateral_velocity_m_s: float = 0.0) -> Odometry:
    """``sim/contact_truth``, for evaluation only, in ``forearm_skin``: ``pose.position.x`` = c
    [m], ``.y`` = across [m], ``.z`` = the gap between the body (bottle, ball) and the skin [m]
    (0 in contact); ``twist.linear.x`` = dc/dt [m/s], ``.y`` = the rate across [m/s]."""
    truth = Odometry()
    truth.header.stamp = stamp
    truth.header.frame_id = SKIN_FRAME_ID
    truth.child_frame_id = BOTTLE_CONTACT_FRAME_ID
    truth.pose.pose.position.x = position_m
    truth.pose.pose.position.y = lateral_m
    truth.pose.pose.position.z = gap_m
    truth.pose.pose.orientation.w = 1.0
    truth.twist.twist.linear.x = velocity_m_s
    truth.twist.twist.linear.y = lateral_velocity_m_s
    return truth


@dataclass(frozen=True)
class ContactTruthMessage:
    stamp_s: float
    position_m: float
    lateral_m: float
    gap_m: float
    velocity_m_s: float
    lateral_velocity_m_s: float = 0.0


def read_truth_message(msg: Odometry) -> ContactTruthMessage:
    """The reader of :func:`truth_message`."""
    p = msg.pose.pose.position
    return ContactTruthMessage(from_time(msg.header.stamp), p.x, p.y, p.z,
                               msg.twist.twist.linear.x, msg.twist.twist.linear.y)


def tilt_message(stamp: Time, alpha: float, rate: float, roll: float | None = None,
                 roll_rate: float = 0.0) -> JointState:
    """``controller/forearm_tilt``: sensor_msgs/JointState with the virtual joint
    ``forearm_tilt`` (``position`` = alpha [rad], ``velocity`` = its rate [rad/s]) and, from a
    two-axis controller, ``forearm_roll_tilt`` (the forearm's roll about its own axis)."""
    msg = JointState()
    msg.header.stamp = stamp
    if roll is None:
        msg.name = [TILT_JOINT]
        msg.position = [float(alpha)]
        msg.velocity = [float(rate)]
    else:
        msg.name = [TILT_JOINT, ROLL_JOINT]
        msg.position = [float(alpha), float(roll)]
        msg.velocity = [float(rate), float(roll_rate)]
    return msg


def read_tilt_message(msg: JointState) -> tuple[float, float | None, float]:
    """(alpha [rad], roll [rad] or None, stamp [s]) of a tilt command; InputError names a field
    that is not one ``forearm_tilt`` position, or it and one ``forearm_roll_tilt``."""
    names = list(msg.name)
    if names not in ([TILT_JOINT], [TILT_JOINT, ROLL_JOINT]) or len(msg.position) != len(names):
        raise InputError("name", f"expected ['{TILT_JOINT}'] or ['{TILT_JOINT}', "
                                 f"'{ROLL_JOINT}'] with a position each, got {names} / "
                                 f"{len(msg.position)} positions")
    roll = msg.position[1] if len(names) == 2 else None
    return msg.position[0], roll, from_time(msg.header.stamp)


def read_impulse_message(msg: Vector3Stamped) -> tuple[str, np.ndarray]:
    """(frame, impulse [N s]) of a push on ``sim/bottle_impulse``; InputError names a field
    that is not finite, beyond +-MAX_IMPULSE_N_S or in another frame than ``forearm_skin`` or
    ``world`` (an empty frame is ``forearm_skin``)."""
    frame = msg.header.frame_id or SKIN_FRAME_ID
    if frame not in (SKIN_FRAME_ID, WORLD_FRAME_ID):
        raise InputError("header.frame_id", f"'{frame}' is neither '{SKIN_FRAME_ID}' nor "
                                            f"'{WORLD_FRAME_ID}'")
    v = np.array([msg.vector.x, msg.vector.y, msg.vector.z])
    for axis, value in zip("xyz", v):
        if not np.isfinite(value) or abs(value) > MAX_IMPULSE_N_S:
            raise InputError(f"vector.{axis}", f"{value} N s is not finite or beyond "
                                               f"+-{MAX_IMPULSE_N_S} N s")
    return frame, v


def ddmpc_status_message(stamp: Time, values: dict) -> Float64MultiArray:
    """``controller/ddmpc_status``: :data:`DDMPC_STATUS` at one control instant (``values``:
    the servo's ``status_values``)."""
    return DDMPC_STATUS.message(from_time(stamp), values)


def read_ddmpc_status(msg) -> dict:
    """The reader of :func:`ddmpc_status_message`, ``"t"`` its stamp; also of the
    diagnostic_msgs/DiagnosticArray that bags recorded before it carry."""
    if isinstance(msg, Float64MultiArray):
        return DDMPC_STATUS.read(msg)
    return {**DDMPC_STATUS.read_text(status_values(msg.status[0])),
            "t": from_time(msg.header.stamp)}


class PredictionMessages:
    """``controller/predicted_contact`` (nav_msgs/Path: pose x = c in ``forearm_skin``, stamps at
    the predicted instants) and ``controller/planned_tilt`` (trajectory_msgs/JointTrajectory:
    the planned inputs), built once per horizon and refilled per publication (building 50 poses
    per solve cost more than the solve)."""

    def __init__(self):
        self._messages: tuple[Path, JointTrajectory] | None = None

    def fill(self, stamp: Time, stamp_s: float, period_s: float, reference_m: float,
             predicted_y: np.ndarray, planned_u: np.ndarray) -> tuple[Path, JointTrajectory]:
        path, plan = self._for_horizon(len(predicted_y), period_s)
        path.header.stamp = stamp
        for k, (pose, y) in enumerate(zip(path.poses, predicted_y)):
            pose.header.stamp = to_time(stamp_s + (k + 1) * period_s)
            pose.pose.position.x = float(y[0] + reference_m)
        plan.header.stamp = stamp
        for point, u in zip(plan.points, planned_u):
            point.positions[0] = float(u[0])
        return path, plan

    def _for_horizon(self, horizon: int, period_s: float) -> tuple[Path, JointTrajectory]:
        if self._messages is None or len(self._messages[0].poses) != horizon:
            path = Path()
            path.header.frame_id = SKIN_FRAME_ID  # c is a coordinate along the skin
            for _ in range(horizon):
                pose = PoseStamped()
                pose.header.frame_id = SKIN_FRAME_ID
                pose.pose.orientation.w = 1.0
                path.poses.append(pose)
            plan = JointTrajectory()
            plan.joint_names = [TILT_JOINT]
            for k in range(horizon):
                t = k * period_s
                plan.points.append(JointTrajectoryPoint(
                    positions=[0.0], time_from_start=Duration(sec=int(t),
                                                              nanosec=int((t % 1) * 1e9))))
            self._messages = (path, plan)
        return self._messages
