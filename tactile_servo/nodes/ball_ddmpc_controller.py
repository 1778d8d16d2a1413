"""ROS 2 node ``ball_ddmpc_controller``: the two-input robust DDMPC (core.ball.ddmpc_servo).

Subscribes ``tactile/features`` (nav_msgs/Odometry from tactile_features with ``dimensions:
2``). Publishes, once per feature message:

* ``controller/forearm_tilt`` (sensor_msgs/JointState, joints ``forearm_tilt`` and
  ``forearm_roll_tilt``), stamped with the feature's stamp, always finite and within the input
  limits;
* ``controller/ddmpc_status`` (the bottle DDMPC's numeric record, ros.codecs.bottle.DDMPC_STATUS,
  ``alpha_rad`` the pitch) at each control instant with a QP step.

The dataset (``dataset_file``: two inputs, four outputs, from ``tactile-servo dataset``) is
loaded at start; one that does not fit stops the node with an error naming the parameter.
"""
from __future__ import annotations

import sys

from std_msgs.msg import Float64MultiArray

from tactile_servo.core.bottle.servo import TiltAnswer
from tactile_servo.nodes.tilt_controller import TiltControllerNode
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import ddmpc_status_message
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.qos import reliable
from tactile_servo.spec.ball_nodes import BallDdmpcControllerParams, ball_ddmpc_servo

__all__ = ["BallDdmpcControllerNode", "BallDdmpcControllerParams", "main"]


class BallDdmpcControllerNode(TiltControllerNode):
    def __init__(self, **kwargs):
        super().__init__("ball_ddmpc_controller", BallDdmpcControllerParams, **kwargs)
        servo = ball_ddmpc_servo(self.params)
        dataset = servo.mpc.dataset
        self.get_logger().info(
            f"dataset {self.params.dataset_file}: {len(dataset.u)} samples at "
            f"{dataset.rate_hz:.1f} Hz, n = {dataset.order}, m = {dataset.u.shape[1]}, "
            f"p = {dataset.y.shape[1]}; {dataset.source}")
        self.status_pub = self.create_publisher(Float64MultiArray, topics.DDMPC_STATUS,
                                                reliable())
        self._solver_status = ""
        self.start(servo)
        self.status.values = lambda: {**self.controller.counters(),
                                      "solver_status": self._solver_status}

    def retune(self, params: BallDdmpcControllerParams) -> None:
        self.servo.retune(params.controller)

    def on_answer(self, msg, answer: TiltAnswer) -> None:
        if answer.status is None:
            return
        self.status_pub.publish(ddmpc_status_message(msg.header.stamp, answer.status))
        self._solver_status = answer.output.step.solver_status


def main(args=None) -> int:
    return spin_node(BallDdmpcControllerNode, "ball_ddmpc_controller", args)


if __name__ == "__main__":
    sys.exit(main())
