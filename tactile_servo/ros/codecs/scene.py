"""What Foxglove's 3-D panel draws, as ROS messages: ``/tf``, the pressure image as a coloured
point cloud on the skin, the bottle or the object as markers.

``/tf`` and ``/tf_static`` are ``tf2_msgs/msg/TFMessage``, which is not among common_interfaces
(and not installable here): :func:`tf_message_cdr` serialises it with the rosbags typestore of
Jazzy (pure Python, the same CDR as rmw_fastrtps), for the Foxglove bridge and for bags;
:func:`tf_definition` is its ``ros2msg`` schema. Nothing here needs tf2_msgs.
"""
from __future__ import annotations

import array
import functools
import math

import numpy as np
from geometry_msgs.msg import Point, Quaternion
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from tactile_servo.core.robot_frames import LinkTransform
from tactile_servo.ros.bag import message_definition
from tactile_servo.ros.codecs.common import to_time

__all__ = ["TF_TYPE", "tf_definition", "tf_message_cdr", "pressure_cloud",
           "pressure_colours", "COLOURMAP", "bottle_marker", "object_markers"]

TF_TYPE = "tf2_msgs/msg/TFMessage"


@functools.cache
def tf_definition() -> str:
    """The ``ros2msg`` schema of ``tf2_msgs/msg/TFMessage`` (its nested types installed)."""
    return message_definition(TF_TYPE, "geometry_msgs/TransformStamped[] transforms\n")


@functools.cache
def _typestore():
    from rosbags.typesys import Stores, get_typestore  # the TF path only (a heavier import)

    return get_typestore(Stores.ROS2_JAZZY)


def tf_message_cdr(stamp_s: float, transforms: list[LinkTransform]) -> bytes:
    """A ``tf2_msgs/msg/TFMessage`` with one ``TransformStamped`` per transform, serialised
    (CDR, little endian) by rosbags' typestore."""
    ts = _typestore()
    t = ts.types
    stamp = to_time(stamp_s)
    header_stamp = t["builtin_interfaces/msg/Time"](sec=stamp.sec, nanosec=stamp.nanosec)
    msg = t[TF_TYPE](transforms=[
        t["geometry_msgs/msg/TransformStamped"](
            header=t["std_msgs/msg/Header"](stamp=header_stamp, frame_id=tr.parent),
            child_frame_id=tr.child,
            transform=t["geometry_msgs/msg/Transform"](
                translation=t["geometry_msgs/msg/Vector3"](*map(float, tr.translation)),
                rotation=t["geometry_msgs/msg/Quaternion"](*map(float, tr.quaternion_xyzw))))
        for tr in transforms])
    return bytes(ts.serialize_cdr(msg, TF_TYPE))


COLOURMAP = "inferno"  # black at no pressure, yellow-white at full scale


@functools.cache
def _colour_table() -> np.ndarray:
    from matplotlib import colormaps

    rgb = np.round(255 * colormaps[COLOURMAP](np.linspace(0.0, 1.0, 256))[:, :3])
    rgb = rgb.astype(np.uint32)
    return (rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2]


def pressure_colours(values: np.ndarray, full_scale: float) -> np.ndarray:
    """uint32 0x00RRGGBB per value, on :data:`COLOURMAP` from 0 to ``full_scale`` (beyond:
    its end)."""
    x = np.clip(np.nan_to_num(np.asarray(values, dtype=float) / max(full_scale, 1e-12)), 0, 1)
    return _colour_table()[np.round(255 * x).astype(int)]


def pressure_cloud(positions_m: np.ndarray, values: np.ndarray, full_scale: float,
                   frame_id: str, stamp) -> PointCloud2:
    """One point per tactel at its calibrated position (the sensor's frame) with fields x, y,
    z, pressure (the frame's value) and rgb (packed as PCL does: a float32 holding 0x00RRGGBB,
    what Foxglove colours by)."""
    n = len(values)
    table = np.zeros(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("pressure", "<f4"),
                               ("rgb", "<u4")])
    table["x"], table["y"], table["z"] = positions_m[:, 0], positions_m[:, 1], positions_m[:, 2]
    table["pressure"] = values
    table["rgb"] = pressure_colours(np.asarray(values, dtype=float), full_scale)
    msg = PointCloud2()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.height, msg.width = 1, n
    msg.fields = [PointField(name=name, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, name in enumerate(("x", "y", "z", "pressure", "rgb"))]
    msg.is_bigendian = False
    msg.point_step = 20
    msg.row_step = 20 * n
    msg.is_dense = True
    msg.data = array.array("B", table.tobytes())
    return msg


def _marker(ns: str, marker_id: int, kind: int, frame_id: str, stamp, xyz, scale,
            rgba, quat_xyzw=(0.0, 0.0, 0.0, 1.0)) -> Marker:
    m = Marker(ns=ns, id=marker_id, type=kind, action=Marker.ADD)
    m.header.frame_id = frame_id
    m.header.stamp = stamp
    m.pose.position = Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))
    m.pose.orientation = Quaternion(x=quat_xyzw[0], y=quat_xyzw[1], z=quat_xyzw[2],
                                    w=quat_xyzw[3])
    m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
    m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    m.frame_locked = True
    return m


_AXIS_Y = (math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4))  # cylinder z-axis -> y
_AXIS_X = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))  # cylinder z-axis -> x


def bottle_marker(position_m: float, lateral_m: float, gap_m: float, radius_m: float,
                  length_m: float, frame_id: str, stamp) -> MarkerArray:
    """The bottle as a cylinder lying across the skin, touching it at the contact (the
    simulator's ground truth: position along the skin, across it, and the gap)."""
    return MarkerArray(markers=[_marker(
        "bottle", 0, Marker.CYLINDER, frame_id, stamp,
        (position_m, lateral_m, radius_m + gap_m), (2 * radius_m, 2 * radius_m, length_m),
        (0.2, 0.6, 0.9, 0.8), _AXIS_Y)])


def object_markers(obj, frame_id: str, stamp) -> MarkerArray:
    """An abacus-like object (:class:`tactile_servo.spec.objects.ObjectConfig`): its body and
    bumps, placed as the simulator builds them (body top at z = 0)."""
    grey, bead = (0.55, 0.5, 0.45, 1.0), (0.8, 0.55, 0.2, 1.0)
    markers = [_marker("object", 0, Marker.CUBE, frame_id, stamp,
                       (0.0, obj.body_start_y_m + obj.body_length_m / 2,
                        -obj.body_height_m / 2),
                       (obj.body_width_m, obj.body_length_m, obj.body_height_m), grey)]
    for i, (kind, y, size, height) in enumerate(zip(obj.kinds, obj.positions_y_m, obj.sizes_m,
                                                     obj.heights_m), start=1):
        if kind == "box":
            markers.append(_marker("object", i, Marker.CUBE, frame_id, stamp,
                                   (0.0, y, height / 2), (obj.body_width_m, 2 * size, height),
                                   bead))
        elif kind == "sphere":
            markers.append(_marker("object", i, Marker.SPHERE, frame_id, stamp,
                                   (0.0, y, height - size), (2 * size,) * 3, bead))
        else:  # a disc across x
            markers.append(_marker("object", i, Marker.CYLINDER, frame_id, stamp,
                                   (0.0, y, height - size),
                                   (2 * size, 2 * size, obj.body_width_m), bead, _AXIS_X))
    return MarkerArray(markers=markers)
