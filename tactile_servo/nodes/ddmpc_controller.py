"""ROS 2 node ``ddmpc_controller``: the robust data-driven MPC (tactile_servo.core.ddmpc_servo).

Sees only the features and its own commands. Subscribes ``tactile/features`` (nav_msgs/Odometry).
Publishes, once per feature message (holding the input between control instants, every
``controller.sample_every``-th message):

* ``controller/forearm_tilt`` (sensor_msgs/JointState, joint ``forearm_tilt``), stamped with the
  feature's stamp, always finite and within the input limits;
* ``controller/ddmpc_status`` (diagnostic_msgs/DiagnosticArray, one status per control instant):
  solver status, iterations, solve time, max|sigma|, slack ratio (bound (10)), fallback flag;
  level WARN on a fallback;
* ``controller/predicted_contact`` (nav_msgs/Path): the predicted contact position over the
  horizon (pose x in ``forearm_link``, stamps at the predicted instants), and
  ``controller/planned_tilt`` (trajectory_msgs/JointTrajectory): the planned inputs.

The dataset (``dataset_file``, from ``tactile-servo dataset``) is loaded at start; one that is not
persistently exciting or does not match the configuration stops the node with an error naming
the parameter.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field

from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.ddmpc import Dataset, DatasetError
from tactile_servo.core.ddmpc_servo import DdmpcServo, DdmpcServoConfig
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.messages import FeatureSample, to_time
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.tilt_controller import TILT_JOINT, TiltControllerNode

FRAME = "forearm_link"


@dataclass
class DdmpcControllerParams:
    dataset_file: str = param("datasets/bottle_ddmpc.npz", "dataset from `tactile-servo "
                              "dataset` (.npz); relative: from the working directory, else the "
                              "package's config folder")
    publish_prediction: bool = param(True, "publish the predicted contact and planned tilt")
    controller: DdmpcServoConfig = field(default_factory=DdmpcServoConfig)


def load_dataset(path_param: str) -> Dataset:
    try:
        return Dataset.load(resolve_config_path(path_param))
    except (DatasetError, FileNotFoundError) as e:
        raise ConfigError("dataset_file", path_param, f"a readable dataset ({e})") from e


class DdmpcControllerNode(TiltControllerNode):
    def __init__(self, **kwargs):
        super().__init__("ddmpc_controller", DdmpcControllerParams, **kwargs)
        dataset = load_dataset(self.params.dataset_file)
        try:
            self.servo = DdmpcServo(dataset, self.params.controller)
        except DatasetError as e:
            raise ConfigError("dataset_file", self.params.dataset_file, str(e)) from e
        except ConfigError as e:  # the core names fields of DdmpcConfig
            raise e.with_prefix("controller.ddmpc.") from e
        self.get_logger().info(
            f"dataset {self.params.dataset_file}: {len(dataset.u)} samples at "
            f"{dataset.rate_hz:.1f} Hz, n = {dataset.order}, p = {dataset.y.shape[1]}, "
            f"eps_bar = {list(dataset.eps_bar)}; {dataset.source}")
        self.status_pub = self.create_publisher(DiagnosticArray, "controller/ddmpc_status",
                                                self.qos)
        self.path_pub = self.create_publisher(Path, "controller/predicted_contact", self.qos)
        self.plan_pub = self.create_publisher(JointTrajectory, "controller/planned_tilt",
                                              self.qos)
        self.start()

    @property
    def alpha(self) -> float:
        return self.servo.alpha

    def control(self, sample: FeatureSample, stamp_msg) -> float:
        out = self.servo.update(sample.in_contact, sample.position_m, sample.velocity_m_s)
        if out.step is not None:
            self.publish_step(stamp_msg, sample.stamp_s, out)
        return out.alpha

    def publish_step(self, stamp_msg, stamp: float, out) -> None:
        step = out.step
        status = DiagnosticStatus()
        status.name = "ddmpc"
        status.level = DiagnosticStatus.OK if step.ok else DiagnosticStatus.WARN
        status.message = step.status if step.ok else f"fallback: {step.status}"
        values = {"solver_status": step.status, "ok": str(step.ok).lower(),
                  "iterations": str(step.iterations),
                  "solve_time_ms": f"{step.solve_time_s * 1e3:.4f}",
                  "max_abs_sigma": f"{step.max_abs_sigma:.6g}",
                  "slack_ratio": f"{step.slack_ratio:.6g}", "alpha_rad": f"{out.alpha:.9g}",
                  "data_swaps": str(self.servo.swaps)}
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray()
        array.header.stamp = stamp_msg
        array.status = [status]
        self.status_pub.publish(array)
        if not self.params.publish_prediction or len(step.predicted_y) == 0:
            return
        period = 1.0 / self.servo.rate_hz
        path = Path()
        path.header.stamp = stamp_msg
        path.header.frame_id = FRAME
        ref = self.params.controller.reference_m
        for k, y in enumerate(step.predicted_y):
            pose = PoseStamped()
            pose.header.frame_id = FRAME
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
