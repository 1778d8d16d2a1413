"""ROS 2 node ``ddmpc_controller``: the robust data-driven MPC (tactile_servo.core.ddmpc_servo).

Sees only the features and its own commands. Subscribes ``tactile/features`` (nav_msgs/Odometry).
Publishes, once per feature message (holding the input between control instants, every
``controller.sample_every``-th message):

* ``controller/forearm_tilt`` (sensor_msgs/JointState, joint ``forearm_tilt``), stamped with the
  feature's stamp, always finite and within the input limits;
* ``controller/ddmpc_status`` (diagnostic_msgs/DiagnosticArray, one status per control instant):
  step status (core.ddmpc.StepStatus) and the solver's own status, iterations, solve time,
  max|sigma|, slack ratio (bound (10)), fallback flag;
  level WARN on a fallback;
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

from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tactile_servo.core.servo import FeatureSample, ServoOutput
from tactile_servo.pipeline import DdmpcControllerParams, ddmpc_servo, ddmpc_status_values
from tactile_servo.ros.messages import SKIN_FRAME, to_time
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.tilt_controller import TILT_JOINT, TiltControllerNode

__all__ = ["DdmpcControllerNode", "DdmpcControllerParams", "main"]


class DdmpcControllerNode(TiltControllerNode):
    def __init__(self, **kwargs):
        super().__init__("ddmpc_controller", DdmpcControllerParams, **kwargs)
        servo = ddmpc_servo(self.params)
        dataset = servo.mpc.dataset
        self.get_logger().info(
            f"dataset {self.params.dataset_file}: {len(dataset.u)} samples at "
            f"{dataset.rate_hz:.1f} Hz, n = {dataset.order}, p = {dataset.y.shape[1]}, "
            f"eps_bar = {list(dataset.eps_bar)}; {dataset.source}")
        self.status_pub = self.create_publisher(DiagnosticArray, "controller/ddmpc_status",
                                                self.qos)
        self.path_pub = self.create_publisher(Path, "controller/predicted_contact", self.qos)
        self.plan_pub = self.create_publisher(JointTrajectory, "controller/planned_tilt",
                                              self.qos)
        self._prediction = None  # (Path, JointTrajectory), reused
        self._solves = 0
        self.start(servo)

    def retune(self, params: DdmpcControllerParams) -> None:
        self.servo.retune(params.controller)

    def on_output(self, msg, sample: FeatureSample, out: ServoOutput) -> None:
        if out.step is not None:
            self.publish_step(msg.header.stamp, sample.stamp_s, out)

    def publish_step(self, stamp_msg, stamp: float, out: ServoOutput) -> None:
        step = out.step
        status = DiagnosticStatus()
        status.name = "ddmpc"
        status.level = DiagnosticStatus.OK if step.ok else DiagnosticStatus.WARN
        status.message = step.status.value if step.ok else f"fallback: {step.status.value}"
        values = ddmpc_status_values(step, out.alpha, self.servo.swaps)
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray()
        array.header.stamp = stamp_msg
        array.status = [status]
        self.status_pub.publish(array)
        self._solves += 1
        if (not self.params.publish_prediction or len(step.predicted_y) == 0
                or (self._solves - 1) % self.params.prediction_every):
            return
        period = 1.0 / self.servo.rate_hz
        ref = self.params.controller.reference_m
        path, plan = self._prediction_messages(len(step.predicted_y), period)
        path.header.stamp = stamp_msg
        for k, (pose, y) in enumerate(zip(path.poses, step.predicted_y)):
            pose.header.stamp = to_time(stamp + (k + 1) * period)
            pose.pose.position.x = float(y[0] + ref)
        self.path_pub.publish(path)
        plan.header.stamp = stamp_msg
        for point, u in zip(plan.points, step.planned_u):
            point.positions[0] = float(u)
        self.plan_pub.publish(plan)

    def _prediction_messages(self, horizon: int, period: float):
        """The Path and JointTrajectory, built once and refilled per publication (building 50
        poses per solve cost more than the solve)."""
        if self._prediction is None or len(self._prediction[0].poses) != horizon:
            path = Path()
            path.header.frame_id = SKIN_FRAME  # c is a coordinate along the skin
            for _ in range(horizon):
                pose = PoseStamped()
                pose.header.frame_id = SKIN_FRAME
                pose.pose.orientation.w = 1.0
                path.poses.append(pose)
            plan = JointTrajectory()
            plan.joint_names = [TILT_JOINT]
            for k in range(horizon):
                t = k * period
                plan.points.append(JointTrajectoryPoint(
                    positions=[0.0], time_from_start=Duration(sec=int(t),
                                                              nanosec=int((t % 1) * 1e9))))
            self._prediction = (path, plan)
        return self._prediction


def main(args=None) -> int:
    return spin_node(DdmpcControllerNode, "ddmpc_controller", args)


if __name__ == "__main__":
    sys.exit(main())
