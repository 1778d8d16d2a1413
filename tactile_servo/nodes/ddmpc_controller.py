"""ROS 2 node ``ddmpc_controller``: the robust data-driven MPC (core.bottle.ddmpc_servo).

Sees only the features and its own commands. Subscribes ``tactile/features`` (nav_msgs/Odometry).
Publishes, once per feature message (holding the input between control instants, every
``controller.sample_every``-th message):

* ``controller/forearm_tilt`` (sensor_msgs/JointState, joint ``forearm_tilt``), stamped with the
  feature's stamp, always finite and within the input limits;
* ``controller/ddmpc_status`` (std_msgs/Float64MultiArray, a numeric record per control instant,
  elements named by its dimension's label: ros.codecs.bottle.DDMPC_STATUS): step status (the
  index of core.bottle.ddmpc.StepStatus), ok (1/0; 0 on a fallback), iterations, solve time,
  max|sigma|, slack ratio (bound (10)), the command, data swaps; the solver's own status text is
  in the node's state on /diagnostics (``solver_status``);
* ``controller/predicted_contact`` (nav_msgs/Path): the predicted contact position over the
  horizon (pose x = c in ``forearm_skin``, the features' frame; stamps at the predicted
  instants), and
  ``controller/planned_tilt`` (trajectory_msgs/JointTrajectory): the planned inputs; both at
  every ``prediction_every``-th solve.

The dataset (``dataset_file``, from ``tactile-servo dataset``) is loaded at start; one that is not
persistently exciting or does not match the configuration stops the node with an error naming
the parameter.
"""
from __future__ import annotations

import sys

from nav_msgs.msg import Path
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from tactile_servo.core.bottle.servo import TiltAnswer
from tactile_servo.nodes.tilt_controller import TiltControllerNode
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import PredictionMessages, ddmpc_status_message
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.qos import reliable
from tactile_servo.spec.bottle_nodes import DdmpcControllerParams, ddmpc_servo

__all__ = ["DdmpcControllerNode", "DdmpcControllerParams", "main"]


class DdmpcControllerNode(TiltControllerNode):
    def __init__(self, **kwargs):
        super().__init__("ddmpc_controller", DdmpcControllerParams, **kwargs)
        servo = ddmpc_servo(self.params)
        self.get_logger().info(f"dataset {self.params.dataset_file}: {servo.data_summary()}")
        self.status_pub = self.create_publisher(Float64MultiArray, topics.DDMPC_STATUS,
                                                reliable())
        self.path_pub = self.create_publisher(Path, topics.PREDICTED_CONTACT, reliable())
        self.plan_pub = self.create_publisher(JointTrajectory, topics.PLANNED_TILT, reliable())
        self.prediction = PredictionMessages()
        self._solves = 0
        self._solver_status = ""
        self.start(servo)
        self.status.values = lambda: {**self.controller.counters(),
                                      "solver_status": self._solver_status}

    def retune(self, params: DdmpcControllerParams) -> None:
        self.servo.retune(params.controller)

    def on_answer(self, msg, answer: TiltAnswer) -> None:
        if answer.status is None:  # not a control instant with a QP step
            return
        step = answer.output.step
        self.status_pub.publish(ddmpc_status_message(msg.header.stamp, answer.status))
        self._solver_status = step.solver_status
        self._solves += 1
        if (not self.params.publish_prediction or len(step.predicted_y) == 0
                or (self._solves - 1) % self.params.prediction_every):
            return
        path, plan = self.prediction.fill(msg.header.stamp, answer.sample.features.stamp_s,
                                          1.0 / self.servo.rate_hz,
                                          self.params.controller.reference_m,
                                          step.predicted_y, step.planned_u)
        self.path_pub.publish(path)
        self.plan_pub.publish(plan)


def main(args=None) -> int:
    return spin_node(DdmpcControllerNode, "ddmpc_controller", args)


if __name__ == "__main__":
    sys.exit(main())
