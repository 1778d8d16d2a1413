"""ROS 2 node ``tactile_features``: pressure frames -> contact features y = [c, c_dot] (eq. 1-3).

Subscribes ``skin/frame`` (sensor_msgs/Image 32FC1, force per tactel [N]) and the latched
``skin/layout`` (sensor_msgs/PointCloud2): the one source of truth for each tactel's calibrated
position, dead flag and row sample time. The layout file (parameter ``layout_file``, the same the
skin uses) gives only the matrix (shape, pitch); the message must match it. Frames that arrive
before the layout are kept (up to ``max_frames_before_layout``) and processed once it is in.

Publishes, once per valid frame (the core :class:`~tactile_servo.core.features.FeaturePipeline`):

* ``tactile/features`` (nav_msgs/Odometry): c in ``pose.pose.position.x`` [m], the lateral
  centre of pressure in ``.y``, c_dot in ``twist.twist.linear.x`` [m/s], stamped with the
  region's effective sample time; no contact is ``pose.covariance[0] = -1`` ("no estimate"),
  see :mod:`tactile_servo.ros.messages`, the one writer and reader of this message;
* ``tactile/contact_info`` (sensor_msgs/JointState used as a stamped named vector): names
  ``normal_force_n``, ``contact_area_m2``, ``region_tactels``, ``in_contact`` (1/0) in ``position``.

Frames of the wrong encoding or size, or with NaN/inf tactels, and a layout that does not fit
the layout file are rejected with an error naming the field; nothing is published for them.
"""
from __future__ import annotations

import sys
from collections import deque
import numpy as np
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, JointState, PointCloud2

from tactile_servo.core.errors import InputError
from tactile_servo.core.skin_layout import SkinCalibration, SkinLayout
from tactile_servo.pipeline import (TactileFeaturesParams, calibration_from_points,
                                    feature_pipeline, load_skin_layout)
from tactile_servo.ros.messages import (contact_info_message, features_message, from_time,
                                        image_to_array, read_layout_cloud)
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.node_status import OK, WARN, NodeStatus
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.throttle import RejectLog

__all__ = ["TactileFeaturesNode", "TactileFeaturesParams", "calibration_from_layout", "main"]


def calibration_from_layout(layout: SkinLayout, msg: PointCloud2) -> tuple[SkinCalibration,
                                                                           np.ndarray]:
    """(calibration, row sample offsets) of a ``skin/layout`` message for the matrix ``layout``;
    InputError names the field that does not fit."""
    return calibration_from_points(layout, read_layout_cloud(msg))


class TactileFeaturesNode(Node):
    def __init__(self, **kwargs):
        super().__init__("tactile_features", **kwargs)
        self.params: TactileFeaturesParams = declare_config(self, TactileFeaturesParams)
        reject_unknown_parameters(self)
        self.layout = load_skin_layout(self.params.layout_file)
        self.pipeline = None  # built from the first valid skin/layout
        self.waiting: deque = deque(maxlen=self.params.max_frames_before_layout)
        self.dropped_before_layout = 0
        self.rejects = RejectLog(self.get_logger())
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub_features = self.create_publisher(Odometry, "tactile/features", qos)
        self.pub_info = self.create_publisher(JointState, "tactile/contact_info", qos)
        self.status = NodeStatus(self, self.rejects, self.status_values)
        self.status.set(WARN, "waiting for skin/layout")
        subscribe(self, PointCloud2, "skin/layout", self.on_layout, latched)
        subscribe(self, Image, "skin/frame", self.on_frame, qos)

    def status_values(self) -> dict:
        values = {"frames_dropped_before_layout": self.dropped_before_layout}
        if self.pipeline is not None:
            values.update(self.pipeline.health.as_dict())
        return values

    def on_layout(self, msg: PointCloud2) -> None:
        self.status.count("skin/layout")
        try:
            calibration, offsets = calibration_from_layout(self.layout, msg)
        except InputError as exc:
            self.rejects.reject("skin/layout", exc.field, str(exc), "layout ignored")
            return
        first = self.pipeline is None
        self.pipeline = feature_pipeline(self.params, calibration, offsets)
        self.status.set(OK, "layout received: waiting for frames")
        self.get_logger().info(
            f"skin layout: {self.layout.count} tactels, {int(calibration.dead.sum())} dead, "
            f"last row sampled {1e3 * float(offsets.max()):.2f} ms after the frame stamp; "
            f"velocity filter '{self.params.velocity.kind}'")
        if first:
            while self.waiting:
                self.on_frame(self.waiting.popleft())

    def on_frame(self, msg: Image) -> None:
        self.status.count("skin/frame")
        if self.pipeline is None:
            if len(self.waiting) == self.waiting.maxlen:
                self.dropped_before_layout += 1
            self.waiting.append(msg)
            return
        try:
            image = image_to_array(msg, self.pipeline.extractor.shape)
            f = self.pipeline.update(from_time(msg.header.stamp), image)
        except InputError as exc:  # ImageError, FrameError
            self.rejects.reject("skin/frame", exc.field, str(exc), "frame skipped")
            self.status.set(WARN, f"rejected frame ({exc.field}): skipped")
            return
        degraded, state = self.pipeline.health.state()
        self.status.set(WARN if degraded else OK, state)
        out = features_message(f)
        self.pub_features.publish(out)
        self.pub_info.publish(contact_info_message(f, out.header))


def main(args=None) -> int:
    return spin_node(TactileFeaturesNode, "tactile_features", args)


if __name__ == "__main__":
    sys.exit(main())
