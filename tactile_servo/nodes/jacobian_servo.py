"""ROS 2 node ``jacobian_servo``: paper 001's tactile servo with the dynamic Jacobian estimator
(tactile_servo.core.pad.jacobian_servo).

Sees only the pad's pressure images and its own commands. Subscribes ``pad/image``
(sensor_msgs/Image, 32FC1, the demonstration's rows x cols). Publishes, once per image:

* ``controller/jacobian_status`` (std_msgs/Float64MultiArray, a numeric record per image,
  elements named by its dimension's label: ros.codecs.pad.JACOBIAN_STATUS; element 0 the
  image's stamp): servo status (index of ServoStatus), desired step index and steps in all, NCC
  with the desired step, condition number of the estimate, the last update's status (index) and
  size, the commanded velocity, the travel error (published first: the simulator waits for the
  command). The node's state on /diagnostics says it in words: OK while following or complete,
  WARN without contact or paused, ERROR on a failed step or an unusable input or estimate;
* ``pad/cmd_twist`` (geometry_msgs/TwistStamped, frame ``world``, stamped with the image's stamp):
  the pad velocity, ``linear.y``, ``linear.z`` [m/s], ``angular.x`` (roll) [rad/s]; always
  finite and within ``servo.pi.max_velocity``; zero once complete or failed.

A malformed image (encoding, size) is rejected naming the field and the pad is stopped (zero
velocity); a non-finite one stops it through the servo (status BAD_INPUT). The PI law's gains,
integral time and velocity limits can be set while running (``set_parameters``, validated as
at start-up; they act from the next image on). Services: ``~/pause`` (std_srvs/SetBool: the pad
stops, status PAUSED), ``~/reset`` (std_srvs/Trigger: step 0 and the initial Jacobian) and
``~/rearm`` (std_srvs/Trigger: after a failed step, try it again with the estimate as it is).
"""
from __future__ import annotations

import sys

from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Float64MultiArray

from tactile_servo.core.errors import InputError, Rejection
from tactile_servo.core.pad.jacobian_servo import PadServoOutput, ServoStatus
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import (ERROR, OK, WARN, from_time, image_to_array,
                                      jacobian_status_message, twist_message)
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.node_status import NodeStatus
from tactile_servo.ros.params import (accept_live_parameters, declare_config,
                                      reject_unknown_parameters, subscribe)
from tactile_servo.ros.qos import reliable
from tactile_servo.ros.services import offer_pause, offer_trigger
from tactile_servo.spec.pad_nodes import JacobianServoParams, jacobian_servo

__all__ = ["JacobianServoNode", "JacobianServoParams", "main"]

LEVELS = {ServoStatus.FOLLOWING: OK, ServoStatus.SEARCHING: OK, ServoStatus.COMPLETE: OK,
          ServoStatus.NO_CONTACT: WARN, ServoStatus.FAILED: ERROR, ServoStatus.BAD_INPUT: ERROR,
          ServoStatus.BAD_JACOBIAN: ERROR, ServoStatus.PAUSED: WARN,
          ServoStatus.FORCE_LIMIT: ERROR}
PAD_STOPPED = "pad stopped"  # a malformed image: zero velocity


class JacobianServoNode(Node):
    def __init__(self, **kwargs):
        super().__init__("jacobian_servo", **kwargs)
        self.params: JacobianServoParams = declare_config(self, JacobianServoParams)
        reject_unknown_parameters(self)
        self.servo = jacobian_servo(self.params)
        demo = self.servo.sequencer.demo
        self.shape = demo.shape
        self.pub = self.create_publisher(TwistStamped, topics.PAD_TWIST, reliable())
        self.status_pub = self.create_publisher(Float64MultiArray, topics.JACOBIAN_STATUS,
                                                reliable())
        self.status = NodeStatus(self, values=lambda: {
            "step": self.servo.sequencer.index, "steps_total": demo.steps,
            "jacobian_resets": self.servo.estimator.resets, "paused": self.servo.paused,
            "halted": self.servo.sequencer.failed_step is not None,
            "contact_force_n": self.servo.force_limit.force_n,
            "force_limit_n": self.servo.force_limit.config.limit_n,
            "force_limit_halts": self.servo.force_limit.halts})
        offer_pause(self, self.servo.pause, self._user_changed)
        offer_trigger(self, topics.RESET_SERVICE, self._reset, self._user_changed)
        offer_trigger(self, topics.REARM_SERVICE, self.servo.rearm, self._user_changed)
        subscribe(self, Image, topics.PAD_IMAGE, self.on_image, reliable(),
                  on_matched=self.status.matched)
        accept_live_parameters(self, JacobianServoParams, lambda: self.params, self._retune)
        self.get_logger().info(
            f"demonstration {self.params.demonstration_file}: {demo.steps} steps of "
            f"{self.shape[0]}x{self.shape[1]} at {demo.rate_hz:g} Hz ({demo.source}); "
            f"Jacobian {self.params.jacobian_file}; update "
            f"{'on' if self.params.servo.update_jacobian else 'off (fixed Jacobian)'}")

    def _reset(self) -> str:
        self.servo.reset()
        return "reset: step 0, the initial Jacobian"

    def _user_changed(self, message: str) -> None:
        self.status.set(WARN if self.servo.paused else OK, message)

    def _retune(self, params: JacobianServoParams) -> None:
        self.servo.retune(params.servo)
        self.params = params

    def on_image(self, msg: Image) -> None:
        self.status.count(topics.PAD_IMAGE)
        try:
            image = image_to_array(msg, self.shape)
        except InputError as exc:
            self.status.reject(topics.PAD_IMAGE, Rejection(exc, PAD_STOPPED), "image", ERROR)
            self.pub.publish(twist_message(msg.header.stamp, (0.0, 0.0, 0.0)))
            return
        out = self.servo.update(from_time(msg.header.stamp), image)
        self.publish_status(msg.header.stamp, out)
        self.status.set(LEVELS[out.status], out.message or out.status.value.lower())
        self.pub.publish(twist_message(msg.header.stamp, out.velocity))

    def publish_status(self, stamp, out: PadServoOutput) -> None:
        values = out.status_values(self.servo.sequencer.demo.steps)
        self.status_pub.publish(jacobian_status_message(stamp, values))


def main(args=None) -> int:
    return spin_node(JacobianServoNode, "jacobian_servo", args)


if __name__ == "__main__":
    sys.exit(main())
