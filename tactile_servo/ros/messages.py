"""Conversions between numpy and common_interfaces messages (fast paths for the 300 Hz loop)."""
from __future__ import annotations

import array
import math
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import Image, PointCloud2, PointField

from tactile_servo.core.errors import InputError

__all__ = ["to_time", "from_time", "image_32fc1", "image_to_array", "ImageError",
           "layout_cloud", "LAYOUT_FIELDS", "FeatureSample", "read_features"]

LAYOUT_FIELDS = ("x", "y", "z", "row", "col", "sample_offset_s", "dead")


class ImageError(InputError):
    """A tactile frame is malformed; ``field`` names the field."""


def to_time(t_s: float) -> Time:
    sec = int(t_s // 1)
    return Time(sec=sec, nanosec=min(int(round((t_s - sec) * 1e9)), 999_999_999))


def from_time(t: Time) -> float:
    return t.sec + t.nanosec * 1e-9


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
    data = np.column_stack([positions_m, rows, cols, sample_offsets_s, dead]).astype(np.float32)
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


@dataclass(frozen=True)
class FeatureSample:
    """What a controller reads from a ``tactile/features`` message (nav_msgs/Odometry)."""

    stamp_s: float
    in_contact: bool
    position_m: float
    velocity_m_s: float
    dt_s: float  # since the last accepted sample (1/300 s for the first)


def read_features(msg, last_stamp_s: float | None) -> tuple[FeatureSample | None, str | None]:
    """(sample, None), or (None, the first unusable field: NaN/inf values, a stamp that does not
    increase past ``last_stamp_s``)."""
    stamp = from_time(msg.header.stamp)
    c, c_dot = msg.pose.pose.position.x, msg.twist.twist.linear.x
    for name, value in (("pose.pose.position.x", c), ("twist.twist.linear.x", c_dot)):
        if not math.isfinite(value):
            return None, name
    if last_stamp_s is not None and stamp <= last_stamp_s:
        return None, "header.stamp"
    dt = 1.0 / 300.0 if last_stamp_s is None else stamp - last_stamp_s
    return FeatureSample(stamp, msg.child_frame_id == "contact", c, c_dot, dt), None
