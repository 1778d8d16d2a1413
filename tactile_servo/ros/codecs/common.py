"""Codecs shared by both papers: stamps, pressure images, tactel layouts, joint states and
commands, statuses on /diagnostics (fast paths for the 300 Hz loop).

"""
from __future__ import annotations

import array
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import Image, JointState, PointCloud2, PointField
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from tactile_servo.core.errors import InputError
from tactile_servo.core.skin_layout import (LAYOUT_FIELDS, LayoutPoints, pack_layout_points,
                                            unpack_layout_points)
from tactile_servo.core.stamps import join_stamp, split_stamp

__all__ = ["to_time", "from_time", "image_32fc1", "image_to_array", "ImageError",
           "layout_cloud", "read_layout_cloud", "LAYOUT_FIELDS", "joint_state_message",
           "key_values", "status_array", "status_values", "OK", "WARN", "ERROR",
           "WORLD_FRAME_ID", "NumericRecord", "STAMP_LABEL", "forward_command_message"]

WORLD_FRAME_ID = "world"  # both robots' base frame
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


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


def joint_state_message(stamp: Time, names: Sequence[str], positions: Sequence[float],
                        velocities: Sequence[float] | None = None) -> JointState:
    """sensor_msgs/JointState: measured joints (the simulators' ``joint_states``) or position
    commands (the IKs' ``joint_commands``), by name."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    if velocities is not None:
        msg.velocity = [float(v) for v in velocities]
    return msg


def forward_command_message(positions: np.ndarray, order: np.ndarray) -> Float64MultiArray:
    """std_msgs/Float64MultiArray of joint positions in a ros2_control
    ``forward_command_controller``'s joint order (``order``: indices into ``positions``), the
    layout left empty as that controller expects."""
    return Float64MultiArray(data=array.array("d", np.asarray(positions, dtype=float)[order]))


def key_values(values: dict[str, object]) -> list[KeyValue]:
    """A status's values as text: floats to 6 significant digits, booleans as true/false."""
    def text(v) -> str:
        if isinstance(v, bool):
            return str(v).lower()
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    return [KeyValue(key=k, value=text(v)) for k, v in values.items()]


def status_array(stamp: Time, name: str, hardware_id: str, level: int, message: str,
                 values: dict[str, object]) -> DiagnosticArray:
    """One diagnostic_msgs/DiagnosticStatus in an array stamped ``stamp`` (what /diagnostics and
    the controllers' status topics carry)."""
    status = DiagnosticStatus(name=name, hardware_id=hardware_id, level=level, message=message)
    status.values = key_values(values)
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array


def status_values(status: DiagnosticStatus) -> dict[str, str]:
    """The reader of a status's values."""
    return {kv.key: kv.value for kv in status.values}


STAMP_LABEL = "stamp_s"  # element 0 of a numeric record: its sample time (sim seconds)


@dataclass(frozen=True)
class NumericRecord:
    """A stamped record of named numbers on ``std_msgs/Float64MultiArray``, the common_interfaces
    type for a numeric vector: a plotting tool reads ``data[i]``, the analysis the same numbers.

    The type has no header and its layout labels dimensions, not elements, so the record is a
    1-D array whose one dimension is labelled with the element names in order, comma-separated
    (``stamp_s,status,ok,...``; ``size`` = ``stride`` = their count), element 0 being the sample
    time. Fields are numbers; ``enums`` fields carry the index of their value in the listed
    values, ``bools`` 1.0 or 0.0, ``ints`` whole numbers; the reader gives each back typed (the
    enum's value as text) and refuses an array whose label or size is not this record's.
    """

    fields: tuple[str, ...]
    enums: dict[str, tuple[str, ...]]
    bools: tuple[str, ...] = ()
    ints: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        return ",".join((STAMP_LABEL, *self.fields))

    def message(self, stamp_s: float, values: dict) -> Float64MultiArray:
        msg = Float64MultiArray()
        n = len(self.fields) + 1
        msg.layout.dim = [MultiArrayDimension(label=self.label, size=n, stride=n)]
        msg.data = array.array("d", [stamp_s, *(self._code(f, values[f]) for f in self.fields)])
        return msg

    def _code(self, field: str, value) -> float:
        if field in self.enums:
            return float(self.enums[field].index(value))
        return float(value)

    def read(self, msg: Float64MultiArray) -> dict:
        """The record's values by name, typed, with ``"t"`` its stamp; InputError names the
        field of an array that is not this record."""
        dims = msg.layout.dim
        if len(dims) != 1 or dims[0].label != self.label:
            raise InputError("layout.dim", f"is {[d.label for d in dims]}, expected one "
                                           f"dimension labelled '{self.label}'")
        if len(msg.data) != len(self.fields) + 1 or dims[0].size != len(msg.data):
            raise InputError("data", f"has {len(msg.data)} values, expected "
                                     f"{len(self.fields) + 1}")
        out = {"t": float(msg.data[0])}
        for field, value in zip(self.fields, msg.data[1:]):
            out[field] = self._typed(field, value)
        return out

    def _typed(self, field: str, value: float):
        if field in self.enums:
            names = self.enums[field]
            k = int(value) if math.isfinite(value) else -1
            if not 0 <= k < len(names) or k != value:
                raise InputError("data", f"{field} = {value} is not a code of {names}")
            return names[k]
        if field in self.bools:
            return bool(value)
        if field in self.ints:
            return int(value)
        return float(value)

    def read_text(self, values: dict[str, str]) -> dict:
        """The same record from the text values of a diagnostic_msgs status (the encoding of
        bags recorded before the numeric one), typed alike; fields it lacks are NaN."""
        out = {}
        for field in self.fields:
            text = values.get(field)
            if text is None:
                out[field] = "" if field in self.enums else math.nan
            elif field in self.enums:
                out[field] = text
            elif field in self.bools:
                out[field] = text == "true"
            elif field in self.ints:
                out[field] = int(float(text))
            else:
                out[field] = float(text)
        return out
