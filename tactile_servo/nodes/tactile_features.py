"""ROS 2 node ``tactile_features``: pressure frames -> contact features y = [c, c_dot] (eq. 1-3).

Subscribes ``skin/frame`` (sensor_msgs/Image 32FC1, force per tactel [N]) and the latched
``skin/layout`` (sensor_msgs/PointCloud2): the one source of truth for each tactel's calibrated
position, dead flag and row sample time. The layout file (parameter ``layout_file``, the same the
skin uses) gives only the matrix (shape, pitch); the message must match it. Frames that arrive
before the layout are kept (up to ``max_frames_before_layout``) and processed once it is in.

Publishes, once per valid frame (the core
:class:`~tactile_servo.core.bottle.feature_pipeline.FeaturePipeline`):

* ``tactile/features`` (nav_msgs/Odometry): c in ``pose.pose.position.x`` [m], the lateral
  centre of pressure in ``.y``, c_dot in ``twist.twist.linear.x`` [m/s], stamped with the
  region's effective sample time; no contact is an infinite variance of c and c_dot
  (``pose.covariance[0]`` and ``twist.covariance[0]`` = +inf: nothing measured), see
  :mod:`tactile_servo.ros.codecs.bottle`, the one writer and reader of this message;
* ``tactile/contact_info`` (std_msgs/Float64MultiArray, a numeric record: its dimension is
  labelled ``stamp_s,normal_force_n,contact_area_m2,region_tactels,in_contact``, in_contact 1/0),
  with the same stamp.

Frames of the wrong encoding or size, or with NaN/inf tactels, and a layout that does not fit
the layout file are rejected with an error naming the field; nothing is published for them.
"""
from __future__ import annotations

import sys
from collections import deque

from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import Float64MultiArray

from tactile_servo.core.bottle.feature_pipeline import FRAME_SKIPPED
from tactile_servo.core.errors import InputError, Rejection
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import (OK, WARN, contact_info_message, features_message, from_time,
                                      image_to_array, read_layout_cloud)
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.node_status import NodeStatus
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.qos import latched, reliable
from tactile_servo.spec.bottle_nodes import (TactileFeaturesParams, calibration_from_points,
                                             feature_pipeline, load_skin_layout)

__all__ = ["TactileFeaturesNode", "TactileFeaturesParams", "main"]

LAYOUT_IGNORED = "layout ignored"


class TactileFeaturesNode(Node):
    def __init__(self, **kwargs):
        super().__init__("tactile_features", **kwargs)
        self.params: TactileFeaturesParams = declare_config(self, TactileFeaturesParams)
        reject_unknown_parameters(self)
        self.layout = load_skin_layout(self.params.layout_file)
        self.pipeline = None  # built from the first valid skin/layout
        self.waiting: deque = deque(maxlen=self.params.max_frames_before_layout)
        self.dropped_before_layout = 0
        self.pub_features = self.create_publisher(Odometry, topics.FEATURES, reliable())
        self.pub_info = self.create_publisher(Float64MultiArray, topics.CONTACT_INFO, reliable())
        self.status = NodeStatus(self, values=self.status_values)
        self.status.set(WARN, "waiting for skin/layout")
        subscribe(self, PointCloud2, topics.SKIN_LAYOUT, self.on_layout, latched(),
                  on_matched=self.status.matched)
        subscribe(self, Image, topics.SKIN_FRAME,
                  self.status.timed(topics.SKIN_FRAME, self.on_frame), reliable(),
                  on_matched=self.status.matched)

    def status_values(self) -> dict:
        values = {"frames_dropped_before_layout": self.dropped_before_layout}
        if self.pipeline is not None:
            values.update(self.pipeline.health.as_dict())
        return values

    def on_layout(self, msg: PointCloud2) -> None:
        self.status.count(topics.SKIN_LAYOUT)
        try:
            calibration, offsets = calibration_from_points(self.layout, read_layout_cloud(msg))
        except InputError as exc:
            self.status.rejects.reject(topics.SKIN_LAYOUT, Rejection(exc, LAYOUT_IGNORED))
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
        self.status.count(topics.SKIN_FRAME)
        if self.pipeline is None:
            if len(self.waiting) == self.waiting.maxlen:
                self.dropped_before_layout += 1
            self.waiting.append(msg)
            return
        try:
            image = image_to_array(msg, self.pipeline.extractor.shape)
        except InputError as exc:
            self.status.reject(topics.SKIN_FRAME, Rejection(exc, FRAME_SKIPPED), "frame")
            return
        answer = self.pipeline.answer(from_time(msg.header.stamp), image)
        if answer.rejected is not None:
            self.status.reject(topics.SKIN_FRAME, answer.rejected, "frame")
            return
        degraded, state = self.pipeline.health.state()
        self.status.set(WARN if degraded else OK, state)
        out = features_message(answer.features)
        self.pub_features.publish(out)
        self.pub_info.publish(contact_info_message(answer.features))


def main(args=None) -> int:
    return spin_node(TactileFeaturesNode, "tactile_features", args)


if __name__ == "__main__":
    sys.exit(main())
