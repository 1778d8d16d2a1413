"""What the controller nodes share: ``tactile/features`` in, ``controller/forearm_tilt`` out.

A feature message with NaN/inf values or a stamp that does not increase is rejected (error naming
the field, at most once per second per field) and the last command is published again, so the
lockstep simulator always gets its answer and the IK never sees NaN. Subclasses implement
:meth:`TiltControllerNode.control` and keep their command in ``alpha``.
"""
from __future__ import annotations

from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from tactile_servo.ros.messages import FeatureSample, read_features
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.throttle import RejectLog

__all__ = ["TILT_JOINT", "tilt_message", "TiltControllerNode"]

TILT_JOINT = "forearm_tilt"


def tilt_message(stamp, alpha: float, rate: float) -> JointState:
    """sensor_msgs/JointState with the single virtual joint ``forearm_tilt``."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = [TILT_JOINT]
    msg.position = [float(alpha)]
    msg.velocity = [float(rate)]
    return msg


class TiltControllerNode(Node):
    def __init__(self, node_name: str, params_type: type, **kwargs):
        super().__init__(node_name, **kwargs)
        self.params = declare_config(self, params_type)
        reject_unknown_parameters(self)
        self.last_stamp: float | None = None
        self.rejects = RejectLog(self.get_logger())
        self.qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(JointState, "controller/forearm_tilt", self.qos)

    def start(self) -> None:
        """Subscribe once the subclass is ready for messages."""
        self.create_subscription(Odometry, "tactile/features", self.on_features, self.qos)

    @property
    def alpha(self) -> float:
        raise NotImplementedError

    def control(self, sample: FeatureSample, stamp_msg) -> float:
        """The new command for an accepted sample."""
        raise NotImplementedError

    def on_features(self, msg: Odometry) -> None:
        previous = self.alpha
        sample, bad = read_features(msg, self.last_stamp)
        if bad is not None:
            self.rejects.reject("tactile/features", bad, f"field '{bad}' is not usable",
                                "last command repeated")
            self.pub.publish(tilt_message(msg.header.stamp, previous, 0.0))
            return
        self.last_stamp = sample.stamp_s
        alpha = self.control(sample, msg.header.stamp)
        self.pub.publish(tilt_message(msg.header.stamp, alpha, (alpha - previous) / sample.dt_s))
