"""What the controller nodes share: ``tactile/features`` in, ``controller/forearm_tilt`` out
(one virtual joint, or two from a two-axis controller: pitch and roll).

The node translates each feature message into the feature record
(:func:`~tactile_servo.ros.codecs.read_features_message`) and hands it to the core
:class:`~tactile_servo.core.bottle.servo.TiltController`, whose rules are the in-process
driver's too: a record with NaN/inf values or a stamp that does not increase is rejected (error
naming the field, at most once per second per field) and the last command is published again,
so the lockstep simulator always gets its answer and the IK never sees NaN. Subclasses build the
servo and may publish more from each answer. Live parameters (gains, reference, limits) can be
changed with ``set_parameters``: validated as at start-up, they take effect at the next control
instant (callbacks run between feature messages). Services (:mod:`tactile_servo.ros.services`):
``~/pause`` (std_srvs/SetBool: the last command is held, published for every feature message;
resumed, the servo starts from it as after an input gap) and ``~/reset`` (std_srvs/Trigger: the
servo back to its start, tilt at rest: the IK's velocity limits bound the arm's move there).
"""
from __future__ import annotations

from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState

from tactile_servo.core.bottle.servo import TiltAnswer, TiltController, TiltServo
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import OK, WARN, read_features_message, tilt_message
from tactile_servo.ros.node_status import NodeStatus
from tactile_servo.ros.params import (accept_live_parameters, declare_config,
                                      reject_unknown_parameters, subscribe)
from tactile_servo.ros.qos import reliable
from tactile_servo.ros.services import offer_pause, offer_trigger
from tactile_servo.spec.bottle_nodes import tilt_controller

__all__ = ["TiltControllerNode"]


class TiltControllerNode(Node):
    controller: TiltController

    def __init__(self, node_name: str, params_type: type, **kwargs):
        super().__init__(node_name, **kwargs)
        self.params = declare_config(self, params_type)
        reject_unknown_parameters(self)
        self.pub = self.create_publisher(JointState, topics.TILT, reliable())

    @property
    def servo(self) -> TiltServo:
        return self.controller.servo

    def start(self, servo: TiltServo) -> None:
        """Take the servo and subscribe (the subclass is ready for messages); from then on the
        live parameters can be set while running."""
        self.controller = tilt_controller(self.params, servo)
        accept_live_parameters(self, type(self.params), lambda: self.params, self._retune)
        self.status = NodeStatus(self, values=self.controller.counters)
        offer_pause(self, self.controller.pause, self._user_changed)
        offer_trigger(self, topics.RESET_SERVICE, self.controller.reset, self._user_changed)
        subscribe(self, Odometry, topics.FEATURES,
                  self.status.timed(topics.FEATURES, self.on_features), reliable(),
                  on_matched=self.status.matched)

    def _user_changed(self, message: str) -> None:
        self.status.set(WARN if self.controller.paused else OK, message)

    def _retune(self, params) -> None:
        self.retune(params)
        self.params = params

    def retune(self, params) -> None:
        """Hand the servo its new live parameters (subclasses: the part their servo takes)."""
        raise NotImplementedError

    def on_answer(self, msg: Odometry, answer: TiltAnswer) -> None:
        """Hook right after each command went out: subclasses publish their status here (after
        it, so that in real time the loop waits for no message only the recorder reads; the
        status carries the frame's stamp, by which the analysis orders it)."""

    def on_features(self, msg: Odometry) -> None:
        self.status.count(topics.FEATURES)
        answer = self.controller.answer(read_features_message(msg))
        self.pub.publish(tilt_message(msg.header.stamp, answer.alpha, answer.rate_rad_s,
                                      answer.roll, answer.roll_rate_rad_s))
        if answer.rejected is not None:
            self.status.rejects.reject(topics.FEATURES, answer.rejected)
        elif not answer.paused:
            self.on_answer(msg, answer)
        degraded, message = answer.state()
        self.status.set(WARN if degraded else OK, message)
