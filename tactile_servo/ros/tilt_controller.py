"""What the controller nodes share: ``tactile/features`` in, ``controller/forearm_tilt`` out.

The node reads each feature message (:func:`tactile_servo.ros.messages.read_features_message`),
admits it through the core :class:`~tactile_servo.core.servo.FeatureGate` and hands the sample to
its :class:`~tactile_servo.core.servo.TiltServo`, exactly as the in-process loop does. A feature
message with NaN/inf values or a stamp that does not increase is rejected (error naming the
field, at most once per second per field) and the last command is published again, so the
lockstep simulator always gets its answer and the IK never sees NaN. Subclasses build the servo
and may publish more from each :class:`~tactile_servo.core.servo.ServoOutput`. Live parameters
(gains, reference, limits) can be changed with ``set_parameters``: validated as at start-up,
they take effect at the next control instant (callbacks run between feature messages).
"""
from __future__ import annotations

from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from tactile_servo.core.errors import InputError
from tactile_servo.core.servo import FeatureSample, ServoOutput, TiltServo, update_servo
from tactile_servo.pipeline import feature_gate
from tactile_servo.ros.messages import read_features_message
from tactile_servo.ros.node_status import OK, WARN, NodeStatus
from tactile_servo.ros.params import (accept_live_parameters, declare_config,
                                     reject_unknown_parameters, subscribe)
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
    servo: TiltServo

    def __init__(self, node_name: str, params_type: type, **kwargs):
        super().__init__(node_name, **kwargs)
        self.params = declare_config(self, params_type)
        reject_unknown_parameters(self)
        self.gate = feature_gate(self.params)
        self.rejects = RejectLog(self.get_logger())
        self.qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(JointState, "controller/forearm_tilt", self.qos)
        self.fallbacks = 0

    def start(self, servo: TiltServo) -> None:
        """Take the servo and subscribe (the subclass is ready for messages); from then on the
        live parameters can be set while running."""
        self.servo = servo
        accept_live_parameters(self, type(self.params), lambda: self.params, self._retune)
        self.status = NodeStatus(self, self.rejects, lambda: {
            "input_gaps": self.gate.gaps, "fallbacks": self.fallbacks,
            "alpha_rad": float(self.servo.alpha)})
        subscribe(self, Odometry, "tactile/features", self.on_features, self.qos)

    def _retune(self, params) -> None:
        self.retune(params)
        self.params = params

    def retune(self, params) -> None:
        """Hand the servo its new live parameters (subclasses: the part their servo takes)."""
        raise NotImplementedError

    @staticmethod
    def state(sample: FeatureSample, out: ServoOutput) -> tuple[int, str]:
        """The node's state after a sample (published on /diagnostics when it changes)."""
        if sample.after_gap:
            return WARN, "input gap: history dropped, resumed from the last command"
        if not sample.in_contact:
            return WARN, "no contact: tilt returning to rest at the rate limit"
        if out.fallback:
            return WARN, f"fallback: {out.fallback}"
        return OK, "servoing"

    def on_output(self, msg: Odometry, sample: FeatureSample, out: ServoOutput) -> None:
        """Hook before each command goes out: subclasses publish their status here (first, so
        that it is out before the simulator, waiting for the command, steps on)."""

    def on_features(self, msg: Odometry) -> None:
        self.status.count("tactile/features")
        previous = self.servo.alpha
        f = read_features_message(msg)
        try:
            sample = self.gate.admit(f.stamp_s, f.in_contact, f.position_m, f.velocity_m_s)
        except InputError as exc:
            self.rejects.reject("tactile/features", exc.field, str(exc), "last command repeated")
            self.status.set(WARN, f"rejected input ({exc.field}): last command repeated")
            self.pub.publish(tilt_message(msg.header.stamp, previous, 0.0))
            return
        out = update_servo(self.servo, sample)
        self.fallbacks += bool(out.fallback)
        self.on_output(msg, sample, out)
        self.status.set(*self.state(sample, out))
        self.pub.publish(tilt_message(msg.header.stamp, out.alpha,
                                      (out.alpha - previous) / sample.dt_s))
