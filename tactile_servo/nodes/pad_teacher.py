"""ROS 2 node ``pad_teacher``: the teach run's programmed motion (core.pad.teach_motion).

Subscribes ``pad/image`` (only for its stamps: one command per frame, so the lockstep simulator
gets its answer). Publishes ``pad/cmd_twist`` (geometry_msgs/TwistStamped, like the servo's)
with the motion's velocity at the image's stamp. The frames of the traverse become the
demonstration (``experiment.demonstration`` of a teach experiment).
"""
from __future__ import annotations

import sys

from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from sensor_msgs.msg import Image

from tactile_servo.core.pad.teach_motion import TeachMotion
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import OK, from_time, twist_message
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.node_status import NodeStatus
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.qos import reliable
from tactile_servo.spec.pad_nodes import PadTeacherParams

__all__ = ["PadTeacherNode", "PadTeacherParams", "main"]


class PadTeacherNode(Node):
    def __init__(self, **kwargs):
        super().__init__("pad_teacher", **kwargs)
        self.params: PadTeacherParams = declare_config(self, PadTeacherParams)
        reject_unknown_parameters(self)
        self.motion = TeachMotion(self.params.motion)
        self.pub = self.create_publisher(TwistStamped, topics.PAD_TWIST, reliable())
        self.status = NodeStatus(self)
        subscribe(self, Image, topics.PAD_IMAGE, self.on_image, reliable(),
                  on_matched=self.status.matched)
        m = self.motion
        self.get_logger().info(f"teaching: traverse from {m.traverse_start_s:.3f} s to "
                               f"{m.traverse_end_s:.3f} s after the first frame")

    def on_image(self, msg: Image) -> None:
        self.status.count(topics.PAD_IMAGE)
        t = from_time(msg.header.stamp)
        self.status.set(OK, "finished" if self.motion.finished(t) else "teaching")
        self.pub.publish(twist_message(msg.header.stamp, self.motion.velocity(t)))


def main(args=None) -> int:
    return spin_node(PadTeacherNode, "pad_teacher", args)


if __name__ == "__main__":
    sys.exit(main())
