"""ROS 2 node ``pad_teacher``: the teach run's programmed motion (tactile_servo.core.teach_motion).

Subscribes ``pad/image`` (only for its stamps: one command per frame, so the lockstep simulator
gets its answer). Publishes ``pad/cmd_twist`` (geometry_msgs/TwistStamped, like the servo's)
with the motion's velocity at the image's stamp. The frames of the traverse become the
demonstration (``experiment.demonstration`` of a teach experiment).
"""
from __future__ import annotations

import sys

from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image

from tactile_servo.core.teach_motion import TeachMotion
from tactile_servo.nodes.jacobian_servo import twist_message
from tactile_servo.pipeline import PadTeacherParams
from tactile_servo.ros.messages import from_time
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.node_status import OK, NodeStatus
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.throttle import RejectLog

__all__ = ["PadTeacherNode", "PadTeacherParams", "main"]


class PadTeacherNode(Node):
    def __init__(self, **kwargs):
        super().__init__("pad_teacher", **kwargs)
        self.params: PadTeacherParams = declare_config(self, PadTeacherParams)
        reject_unknown_parameters(self)
        self.motion = TeachMotion(self.params.motion)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(TwistStamped, "pad/cmd_twist", qos)
        self.status = NodeStatus(self, RejectLog(self.get_logger()), lambda: {})
        subscribe(self, Image, "pad/image", self.on_image, qos)
        m = self.motion
        self.get_logger().info(f"teaching: traverse from {m.traverse_start_s:.3f} s to "
                               f"{m.traverse_end_s:.3f} s after the first frame")

    def on_image(self, msg: Image) -> None:
        self.status.count("pad/image")
        t = from_time(msg.header.stamp)
        self.status.set(OK, "finished" if self.motion.finished(t) else "teaching")
        self.pub.publish(twist_message(msg.header.stamp, self.motion.velocity(t)))


def main(args=None) -> int:
    return spin_node(PadTeacherNode, "pad_teacher", args)


if __name__ == "__main__":
    sys.exit(main())
