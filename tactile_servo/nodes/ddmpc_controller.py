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
  ``controller/planned_tilt`` (trajectory_msgs/JointTrajectory): the planned inputs.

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
        self.start(servo)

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
        if not self.params.publish_prediction or len(step.predicted_y) == 0:
            return
        period = 1.0 / self.servo.rate_hz
        # the predicted c is a coordinate along the skin, in the frame the features measure it
        path = Path()
        path.header.stamp = stamp_msg
        path.header.frame_id = SKIN_FRAME
        ref = self.params.controller.reference_m
        for k, y in enumerate(step.predicted_y):
            pose = PoseStamped()
            pose.header.frame_id = SKIN_FRAME
            pose.header.stamp = to_time(stamp + (k + 1) * period)
            pose.pose.position.x = float(y[0] + ref)
            pose.pose.orientation.w = 1.0
            path.poses.append(pose)
        self.path_pub.publish(path)
        plan = JointTrajectory()
        plan.header.stamp = stamp_msg
        plan.joint_names = [TILT_JOINT]
        for k, u in enumerate(step.planned_u):
            t = k * period
            plan.points.append(JointTrajectoryPoint(
                positions=[float(u)], time_from_start=Duration(sec=int(t),
                                                               nanosec=int((t % 1) * 1e9))))
        self.plan_pub.publish(plan)


def main(args=None) -> int:
    return spin_node(DdmpcControllerNode, "ddmpc_controller", args)


if __name__ == "__main__":
    sys.exit(main())
