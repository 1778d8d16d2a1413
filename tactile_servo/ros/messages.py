"""The project's message codecs: one writer and one reader per message kind (fast paths for the
300 Hz loop). Everything that builds or reads a skin frame, the skin layout or a feature
message, live or from a bag, goes through here.

``tactile/features`` (nav_msgs/Odometry), in standard fields:

* ``header.frame_id`` ``forearm_skin`` (the frame c is measured in), ``child_frame_id``
  ``tactile_contact`` (the frame whose pose this is: the contact);
* ``pose.pose.position.x`` = c [m], ``.y`` = the centre of pressure across [m];
* ``twist.twist.linear.x`` = c_dot [m/s];
* contact: in contact, both covariances are all zeros ("unknown", REP 145 / sensor_msgs); without
  contact, ``pose.covariance[0]`` and ``twist.covariance[0]`` are -1, the sensor_msgs convention
  for "no estimate of this element", and c holds the last contact's value, c_dot is 0;
* ``header.stamp``: the effective sample time of the contact region (>= the frame's stamp).
"""
from __future__ import annotations

import array
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image, JointState, PointCloud2, PointField

from tactile_servo.core.errors import InputError
from tactile_servo.core.features import TactileFeatures
from tactile_servo.core.skin_layout import (LAYOUT_FIELDS, LayoutPoints, pack_layout_points,
                                            unpack_layout_points)
from tactile_servo.core.stamps import join_stamp, split_stamp

__all__ = ["to_time", "from_time", "image_32fc1", "image_to_array", "ImageError",
           "layout_cloud", "read_layout_cloud", "LAYOUT_FIELDS",
           "SKIN_FRAME", "CONTACT_FRAME", "features_message", "contact_info_message",
           "FeatureMessage", "read_features_message", "CONTACT_INFO_NAMES"]

SKIN_FRAME = "forearm_skin"
CONTACT_FRAME = "tactile_contact"
NO_ESTIMATE = -1.0  # covariance[0] of an element that has no estimate (sensor_msgs convention)
CONTACT_INFO_NAMES = ["normal_force_n", "contact_area_m2", "region_tactels", "in_contact"]


class ImageError(InputError):
    """A tactile frame is malformed; ``field`` names the field."""


def to_time(t_s: float) -> Time:
    sec, nanosec = split_stamp(t_s)
    return Time(sec=sec, nanosec=nanosec)


def from_time(t: Time) -> float:
    return join_stamp(t.sec, t.nanosec)


def image_32fc1(values: np.ndarray, msg: Image | None = None) -> Image:
    """A 32FC1 image message from a (rows, cols) array (``msg`` is reused when given)."""
    values = np.ascontiguousarray(values, dtype=np.float32)
    msg = msg or Image()
    msg.height, msg.width = int(values.shape[0]), int(values.shape[1])
    msg.encoding = "32FC1"
    msg.is_bigendian = 0
    msg.step = msg.width * 4
    # array.array from bytes: ~25x faster than assigning a numpy array (see shared notes).
    msg.data = array.array("B", values.tobytes())
    return msg


def image_to_array(msg: Image, shape: tuple[int, int] | None = None) -> np.ndarray:
    """(rows, cols) float32 view of a 32FC1 image; ImageError names the offending field."""
    if msg.encoding != "32FC1":
        raise ImageError("encoding", f"is '{msg.encoding}', expected '32FC1'")
    if shape is not None and (msg.height, msg.width) != tuple(shape):
        raise ImageError("height", f"height x width is {msg.height} x {msg.width}, expected "
                                   f"{shape[0]} x {shape[1]}")
    if msg.step != msg.width * 4:
        raise ImageError("step", f"is {msg.step}, expected {msg.width * 4}")
    if len(msg.data) != msg.height * msg.step:
        raise ImageError("data", f"has {len(msg.data)} bytes, expected {msg.height * msg.step}")
    dtype = ">f4" if msg.is_bigendian else "<f4"
    return np.frombuffer(bytes(msg.data), dtype=dtype).reshape(msg.height, msg.width)


def layout_cloud(positions_m: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                 sample_offsets_s: np.ndarray, dead: np.ndarray, frame_id: str,
                 stamp: Time) -> PointCloud2:
    """The tactel layout as a PointCloud2: one point per tactel (tactel id = point index) with
    fields x, y, z (calibrated position, skin frame, m), row, col (cell in the frame image),
    sample_offset_s (row sample time after the frame stamp) and dead (1.0 = dead)."""
    data = pack_layout_points(positions_m, rows, cols, sample_offsets_s, dead)
    msg = PointCloud2()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.height, msg.width = 1, int(len(data))
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate(LAYOUT_FIELDS)]
    msg.is_bigendian = False
    msg.point_step = 4 * len(LAYOUT_FIELDS)
    msg.row_step = msg.point_step * msg.width
    msg.is_dense = True
    msg.data = array.array("B", data.tobytes())
    return msg


def read_layout_cloud(msg: PointCloud2) -> LayoutPoints:
    """The reader of :func:`layout_cloud`; ImageError names a field that does not match."""
    names = tuple(f.name for f in msg.fields)
    if names != LAYOUT_FIELDS or any(f.datatype != PointField.FLOAT32 for f in msg.fields):
        raise ImageError("fields", f"are {names}, expected float32 {LAYOUT_FIELDS}")
    if msg.point_step != 4 * len(LAYOUT_FIELDS) or msg.is_bigendian:
        raise ImageError("point_step", f"is {msg.point_step}, expected {4 * len(LAYOUT_FIELDS)} "
                                       f"(little endian)")
    n = msg.width * msg.height
    if len(msg.data) != n * msg.point_step:
        raise ImageError("data", f"has {len(msg.data)} bytes, expected {n * msg.point_step}")
    d = np.frombuffer(bytes(msg.data), dtype="<f4").reshape(n, len(LAYOUT_FIELDS))
    if not np.all(np.isfinite(d)):
        raise ImageError("data", "holds non-finite values")
    return unpack_layout_points(d)


def features_message(f: TactileFeatures) -> Odometry:
    """``tactile/features`` for one frame's features (fields: module docstring)."""
    out = Odometry()
    out.header.stamp = to_time(f.stamp_s)
    out.header.frame_id = SKIN_FRAME
    out.child_frame_id = CONTACT_FRAME
    out.pose.pose.position.x = f.position_m
    out.pose.pose.position.y = f.lateral_m
    out.pose.pose.orientation.w = 1.0
    out.twist.twist.linear.x = f.velocity_m_s
    if not f.in_contact:
        out.pose.covariance[0] = NO_ESTIMATE
        out.twist.covariance[0] = NO_ESTIMATE
    return out


def contact_info_message(f: TactileFeatures, header) -> JointState:
    """``tactile/contact_info``: a stamped named vector (sensor_msgs/JointState's ``position``)
    with :data:`CONTACT_INFO_NAMES`."""
    info = JointState()
    info.header = header
    info.name = CONTACT_INFO_NAMES
    info.position = [f.force_n, f.area_m2, float(f.region_tactels), float(f.in_contact)]
    return info


@dataclass(frozen=True)
class FeatureMessage:
    """What a ``tactile/features`` message says (not yet checked: see core.servo.FeatureGate)."""

    stamp_s: float
    in_contact: bool
    position_m: float
    lateral_m: float
    velocity_m_s: float


def read_features_message(msg: Odometry) -> FeatureMessage:
    """The reader of :func:`features_message` (live and from bags)."""
    in_contact = not (msg.pose.covariance[0] == NO_ESTIMATE)
    p = msg.pose.pose.position
    return FeatureMessage(from_time(msg.header.stamp), in_contact, p.x, p.y,
                          msg.twist.twist.linear.x)
