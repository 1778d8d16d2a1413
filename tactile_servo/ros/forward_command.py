"""An IK node's ros2_control output: its joint commands also as std_msgs/Float64MultiArray, in
the joint order a ``forward_command_controller`` is configured with (its ``joints``), on the
topic it listens to (``<controller>/commands``). A JointState carries names; that controller's
input does not, so the order is a parameter (``forward_command.joints``), checked at start-up
against the robot's joints."""
from __future__ import annotations

from typing import Sequence

import numpy as np
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from tactile_servo.core.commands import joint_order
from tactile_servo.core.config import ConfigError
from tactile_servo.ros.codecs import forward_command_message
from tactile_servo.ros.qos import reliable

__all__ = ["ForwardCommandOutput"]


class ForwardCommandOutput:
    def __init__(self, node: Node, robot_joints: Sequence[str]):
        cfg = node.params.forward_command
        try:
            self.order = joint_order(robot_joints, cfg.joints)
        except ConfigError as exc:
            raise exc.with_prefix("forward_command.") from exc
        self.pub = node.create_publisher(Float64MultiArray, cfg.topic, reliable()) \
            if cfg.topic else None

    def publish(self, positions: np.ndarray) -> None:
        if self.pub is not None:
            self.pub.publish(forward_command_message(positions, self.order))
