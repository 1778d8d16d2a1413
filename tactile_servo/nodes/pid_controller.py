"""ROS 2 node ``pid_controller``: the incremental PID baseline (tactile_servo.core.pid).

Subscribes ``tactile/features`` (nav_msgs/Odometry from tactile_features). Publishes, once per
feature message, ``controller/forearm_tilt`` (sensor_msgs/JointState with the single virtual
joint ``forearm_tilt``: ``position`` = alpha [rad], ``velocity`` = its rate [rad/s]) stamped with
the feature's stamp. The command is always finite and within +-``pid.alpha_limit_rad``; a feature
message with NaN/inf values or a stamp that does not increase is rejected (error naming the field)
and the last command is repeated.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from tactile_servo.core.pid import IncrementalPid, PidConfig
from tactile_servo.ros.messages import from_time
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.throttle import RejectLog

TILT_JOINT = "forearm_tilt"


@dataclass
class PidControllerParams:
    pid: PidConfig = field(default_factory=PidConfig)


def tilt_message(stamp, alpha: float, rate: float) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = [TILT_JOINT]
    msg.position = [float(alpha)]
    msg.velocity = [float(rate)]
    return msg


class PidControllerNode(Node):
    def __init__(self, **kwargs):
        super().__init__("pid_controller", **kwargs)
        self.params: PidControllerParams = declare_config(self, PidControllerParams)
        reject_unknown_parameters(self)
        self.pid = IncrementalPid(self.params.pid)
        self.last_stamp: float | None = None
        self.rejects = RejectLog(self.get_logger())
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(JointState, "controller/forearm_tilt", qos)
        self.create_subscription(Odometry, "tactile/features", self.on_features, qos)

    def on_features(self, msg: Odometry) -> None:
        stamp = from_time(msg.header.stamp)
        c = msg.pose.pose.position.x
        c_dot = msg.twist.twist.linear.x
        previous = self.pid.alpha
        bad = next((name for name, v in (("pose.pose.position.x", c),
                                         ("twist.twist.linear.x", c_dot)) if not math.isfinite(v)),
                   None)
        if bad is None and self.last_stamp is not None and stamp <= self.last_stamp:
            bad = "header.stamp"
        if bad is not None:
            self.rejects.reject("tactile/features", bad, f"field '{bad}' is not usable",
                                "last command repeated")
            self.pub.publish(tilt_message(msg.header.stamp, previous, 0.0))
            return
        dt = 1.0 / 300.0 if self.last_stamp is None else stamp - self.last_stamp
        self.last_stamp = stamp
        alpha = self.pid.step(msg.child_frame_id == "contact", c, c_dot, dt)
        self.pub.publish(tilt_message(msg.header.stamp, alpha, (alpha - previous) / dt))


def main(args=None) -> int:
    return spin_node(PidControllerNode, "pid_controller", args)


if __name__ == "__main__":
    sys.exit(main())
