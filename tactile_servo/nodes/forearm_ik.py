"""ROS 2 node ``forearm_ik``: forearm tilt (and optional forearm reference) -> joint commands.

Subscribes ``controller/forearm_tilt`` (sensor_msgs/JointState, joint ``forearm_tilt``, alpha in
``position`` [rad]) and, optionally, ``forearm/reference`` (geometry_msgs/PoseStamped in
``base_link``: where the elbow point of the forearm should be; its orientation is ignored: the
controller owns the tilt), or ``trajectory`` (built in, Fig. 9: the elbow point moves by
``A (1 - cos(2 pi (t - t_0) / T)) / 2``). Publishes ``joint_commands`` (sensor_msgs/JointState, all 7 joints,
wrist held at its initial position) once per tilt message, stamped with that message's stamp
(the simulator's lockstep waits for it).

A tilt that is NaN/inf or beyond ``ik.alpha_limit_rad``, a malformed message or a reference out of
reach is rejected with an error naming the field; the last valid command is published again.
Commands are always within the URDF's position and velocity limits (tactile_servo.core.ik).
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.errors import InputError
from tactile_servo.core.ik import ForearmIk, IkConfig
from tactile_servo.core.robot import ARM_JOINT_NAMES, arm_urdf_path
from tactile_servo.core.trajectory import ReferenceTrajectoryConfig, reference_offset
from tactile_servo.ros.messages import from_time
from tactile_servo.ros.tilt_controller import TILT_JOINT
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.throttle import RejectLog


@dataclass
class ForearmIkParams:
    ik: IkConfig = field(default_factory=IkConfig)
    initial_positions_rad: list[float] = param(
        [-0.7, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0], "joint positions the arm starts from (the "
        "simulator's sim.world.arm.initial_positions_rad); their forearm pose is the reference",
        unit="rad", low=-math.pi, high=math.pi)
    command_period_s: float = param(1.0 / 300.0, "time between tilt messages, for the "
                                    "velocity limit", unit="s", low=1e-4, high=1.0)
    urdf_file: str = param("", "robot URDF ('' = the simulated arm's)")
    # a built-in reference motion (Fig. 9), evaluated at each tilt message's stamp so lockstep
    # runs stay deterministic; a forearm/reference message overrides it
    trajectory: ReferenceTrajectoryConfig = field(default_factory=ReferenceTrajectoryConfig)

    def check(self):
        if len(self.initial_positions_rad) != len(ARM_JOINT_NAMES):
            raise ConfigError("initial_positions_rad", self.initial_positions_rad,
                              f"{len(ARM_JOINT_NAMES)} values ({', '.join(ARM_JOINT_NAMES)})")


class ForearmIkNode(Node):
    def __init__(self, **kwargs):
        super().__init__("forearm_ik", **kwargs)
        self.params: ForearmIkParams = declare_config(self, ForearmIkParams)
        reject_unknown_parameters(self)
        q0 = np.array(self.params.initial_positions_rad)
        self.ik = ForearmIk(self.params.urdf_file or arm_urdf_path(), self.params.ik,
                            ARM_JOINT_NAMES, q0)
        outside = np.flatnonzero((q0 < self.ik.lower) | (q0 > self.ik.upper))
        if outside.size:
            i = int(outside[0])
            raise ConfigError(f"initial_positions_rad[{i}]", float(q0[i]),
                              f"[{self.ik.lower[i]:g}, {self.ik.upper[i]:g}] rad")
        self.command = q0
        self.reference: np.ndarray | None = None
        self.rejects = RejectLog(self.get_logger())
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(JointState, "joint_commands", qos)
        self.create_subscription(JointState, "controller/forearm_tilt", self.on_tilt, qos)
        self.create_subscription(PoseStamped, "forearm/reference", self.on_reference, qos)

    def on_reference(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        position = np.array([p.x, p.y, p.z])
        if not np.all(np.isfinite(position)):
            self.rejects.reject("forearm/reference", "pose.position", "is not finite",
                                "previous reference kept")
            return
        try:  # reachable with the forearm level?
            self.ik.solve(0.0, self.command, math.inf, position)
        except InputError as exc:
            self.rejects.reject("forearm/reference", "pose.position", str(exc),
                                "previous reference kept")
            return
        self.reference = position

    def on_tilt(self, msg: JointState) -> None:
        try:
            if list(msg.name) != [TILT_JOINT] or len(msg.position) != 1:
                raise InputError("name", f"expected exactly ['{TILT_JOINT}'] with one position, "
                                         f"got {list(msg.name)} / {len(msg.position)} positions")
            reference = self.reference
            if reference is None and self.params.trajectory.active:
                reference = self.ik.reference_position + reference_offset(
                    self.params.trajectory, from_time(msg.header.stamp))
            self.command = self.ik.solve(msg.position[0], self.command,
                                         self.params.command_period_s, reference)
        except InputError as exc:
            self.rejects.reject("controller/forearm_tilt", exc.field, str(exc),
                                "last valid command repeated")
        out = JointState()
        out.header.stamp = msg.header.stamp
        out.name = list(ARM_JOINT_NAMES)
        out.position = self.command.tolist()
        self.pub.publish(out)


def main(args=None) -> int:
    return spin_node(ForearmIkNode, "forearm_ik", args)


if __name__ == "__main__":
    sys.exit(main())
