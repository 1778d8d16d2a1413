"""ROS 2 node ``scene_publisher``: what a 3-D view of a run needs, from the graph's own topics.

* ``/robot_description`` (std_msgs/String, latched): the installed URDF (``urdf_file``);
* ``/tf`` (tf2_msgs/TFMessage) from ``joint_states``: every moving URDF joint's child link in its
  parent's frame, by forward kinematics with pinocchio (tactile_servo.core.robot_frames), once
  per ``tf_every`` joint states, and ``/tf_static`` (latched, once) for the fixed joints. Only
  where tf2_msgs is installed (a ROS install; the PyPI wheels have no tf2_msgs): else the
  Foxglove bridge computes the same transforms itself;
* ``scene/pressure_cloud`` (sensor_msgs/PointCloud2): the pressure image as coloured points at
  the tactels' calibrated positions (from the latched layout), every ``cloud_every`` frames;
* ``scene/markers`` (visualization_msgs/MarkerArray): the bottle (from the simulator's contact
  ground truth, in the skin frame) or the object (``object_file``, latched, in the base frame).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import Image, JointState, PointCloud2
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from tactile_servo.core.config import param
from tactile_servo.core.robot import urdf_path
from tactile_servo.core.robot_frames import RobotFrames
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import (ImageError, bottle_marker, from_time, image_to_array,
                                      object_markers, pressure_cloud, read_layout_cloud,
                                      read_truth_message, tf_message_cdr)
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.qos import latched, reliable
from tactile_servo.spec.objects import load_object

__all__ = ["ScenePublisherNode", "ScenePublisherParams", "main"]


@dataclass
class ScenePublisherParams:
    urdf_file: str = param("trx_arm.urdf", "the robot's URDF, in the package's urdf folder "
                           "(or an absolute path)")
    tf_every: int = param(4, "publish /tf every k-th joint state", low=1, high=10000,
                          integer=True)
    frame_topic: str = param(topics.SKIN_FRAME, "the pressure image (32FC1)")
    layout_topic: str = param(topics.SKIN_LAYOUT, "the latched tactel layout")
    cloud_every: int = param(4, "publish the pressure cloud (the bottle marker) every k-th "
                             "frame (ground-truth message)", low=1, high=10000, integer=True)
    full_scale: float = param(0.5, "the pressure that is drawn red (the frame's unit: N per "
                              "tactel for the forearm skin, kPa for the pad)", low=1e-9)
    truth_topic: str = param(topics.CONTACT_TRUTH, "the bottle's contact ground truth ('': "
                             "no bottle)")
    bottle_radius_m: float = param(0.035, "the bottle's radius", unit="m", low=0.001, high=1.0)
    bottle_length_m: float = param(0.2, "the bottle's length", unit="m", low=0.001, high=2.0)
    object_file: str = param("", "an object file (config/objects/*.yaml) to draw, latched, in "
                             "the robot's base frame ('': none)")


class ScenePublisherNode(Node):
    def __init__(self, **kwargs):
        super().__init__("scene_publisher", **kwargs)
        self.params: ScenePublisherParams = declare_config(self, ScenePublisherParams)
        reject_unknown_parameters(self)
        p = self.params
        self.frames = RobotFrames(urdf_path(p.urdf_file))
        self.create_publisher(String, topics.ROBOT_DESCRIPTION, latched()).publish(
            String(data=self.frames.urdf_text))
        self.tf_pub = self._tf_publisher()
        self.joint_count = 0
        subscribe(self, JointState, topics.JOINT_STATES, self.on_joint_states, reliable())
        self.layout = None
        self.frame_count = 0
        self.cloud_pub = self.create_publisher(PointCloud2, topics.PRESSURE_CLOUD, reliable())
        subscribe(self, PointCloud2, p.layout_topic, self.on_layout, latched())
        subscribe(self, Image, p.frame_topic, self.on_frame, reliable())
        if p.object_file:
            self.create_publisher(MarkerArray, topics.SCENE_OBJECT, latched()).publish(
                object_markers(load_object(p.object_file), self.frames.root_link,
                               self.get_clock().now().to_msg()))
        self.truth_count = 0
        if p.truth_topic:
            self.marker_pub = self.create_publisher(MarkerArray, topics.SCENE_MARKERS, reliable())
            subscribe(self, Odometry, p.truth_topic, self.on_truth, reliable())

    def _tf_publisher(self):
        """/tf's publisher, and /tf_static (latched) published once; None without tf2_msgs."""
        try:
            from tf2_msgs.msg import TFMessage
        except ImportError:
            self.get_logger().warning(
                "tf2_msgs is not installed: no /tf from this node (the Foxglove bridge computes "
                "it from joint_states)")
            return None
        self.create_publisher(TFMessage, topics.TF_STATIC, latched()).publish(
            tf_message_cdr(self.get_clock().now().nanoseconds * 1e-9,
                           self.frames.static_transforms()))
        return self.create_publisher(TFMessage, topics.TF, reliable())

    def on_joint_states(self, msg: JointState) -> None:
        self.joint_count += 1
        if self.tf_pub is None or (self.joint_count - 1) % self.params.tf_every:
            return
        try:
            transforms = self.frames.moving_transforms(list(msg.name), list(msg.position))
        except KeyError as exc:
            self.get_logger().warning(f"joint_states: joint {exc} is not in the URDF",
                                      throttle_duration_sec=5.0)
            return
        self.tf_pub.publish(tf_message_cdr(from_time(msg.header.stamp), transforms))

    def on_layout(self, msg: PointCloud2) -> None:
        try:
            self.layout = read_layout_cloud(msg)
        except ImageError as exc:
            self.get_logger().warning(f"{self.params.layout_topic}: {exc}")
            return
        self.sensor_frame = msg.header.frame_id

    def on_frame(self, msg: Image) -> None:
        self.frame_count += 1
        if self.layout is None or (self.frame_count - 1) % self.params.cloud_every:
            return
        try:
            image = image_to_array(msg)
            values = image[self.layout.rows, self.layout.cols]
        except (ImageError, IndexError) as exc:
            self.get_logger().warning(f"{self.params.frame_topic}: {exc}",
                                      throttle_duration_sec=5.0)
            return
        values = np.where(self.layout.dead, 0.0, values)
        self.cloud_pub.publish(pressure_cloud(self.layout.positions_m, values,
                                              self.params.full_scale,
                                              msg.header.frame_id or self.sensor_frame,
                                              msg.header.stamp))

    def on_truth(self, msg: Odometry) -> None:
        self.truth_count += 1
        if (self.truth_count - 1) % self.params.cloud_every:
            return
        truth = read_truth_message(msg)
        self.marker_pub.publish(bottle_marker(truth.position_m, truth.lateral_m, truth.gap_m,
                                              self.params.bottle_radius_m,
                                              self.params.bottle_length_m,
                                              msg.header.frame_id, msg.header.stamp))


def main(args=None) -> int:
    return spin_node(ScenePublisherNode, "scene_publisher", args)


if __name__ == "__main__":
    sys.exit(main())
