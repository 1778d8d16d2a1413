"""ROS 2 node ``forearm_ik``: forearm tilt (and optional forearm reference) -> joint commands.

Subscribes ``controller/forearm_tilt`` (sensor_msgs/JointState, joint ``forearm_tilt``, alpha in
``position`` [rad]) and, optionally, ``forearm/reference`` (geometry_msgs/PoseStamped in
``base_link``: where the elbow point of the forearm should be; its orientation is ignored: the
controller owns the tilt), or ``trajectory`` (built in, Fig. 9: the elbow point moves by
``A (1 - cos(2 pi (t - t_0) / T)) / 2``). Publishes ``joint_commands`` (sensor_msgs/JointState, all 7 joints,
wrist held at its initial position) once per tilt message, stamped with that message's stamp
(the simulator's lockstep waits for it); with ``forward_command.topic``, the same positions also
as std_msgs/Float64MultiArray in ``forward_command.joints`` order, for a ros2_control
``forward_command_controller``.

A tilt that is NaN/inf or beyond ``ik.alpha_limit_rad``, a malformed message or a reference out of
reach is rejected with an error naming the field; the last valid command is published again.
Commands are always within the URDF's position and velocity limits
(tactile_servo.core.bottle.forearm_ik).

Stale commands (``stale.timeout_s`` > 0, judged on the node's clock, sim time with
``use_sim_time``): when the newest valid tilt is older than the timeout, the node levels the
forearm at ``stale.level_rate_rad_s`` on its own, publishing every ``stale.check_period_s``
(stamped with the node's clock), until a fresh tilt arrives. Why levelling and not holding: a
held tilt keeps rolling the bottle one way; level, it only rolls on what it had. Off by default
(lockstep runs wait for every command anyway); for a real-time run:
``--set forearm_ik.stale.timeout_s=0.05 --set forearm_ik.use_sim_time=true``.
"""
from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from tactile_servo.core.bottle.forearm_ik import ForearmCommander
from tactile_servo.core.commands import LAST_VALID_REPEATED, CommandAnswer
from tactile_servo.core.errors import InputError, Rejection
from tactile_servo.core.robot import ARM_JOINT_NAMES
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import OK, WARN, joint_state_message, read_tilt_message
from tactile_servo.ros.forward_command import ForwardCommandOutput
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.node_status import NodeStatus
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.qos import reliable
from tactile_servo.spec.bottle_nodes import ForearmIkParams

__all__ = ["ForearmIkNode", "ForearmIkParams", "main"]


class ForearmIkNode(Node):
    def __init__(self, **kwargs):
        super().__init__("forearm_ik", **kwargs)
        self.params: ForearmIkParams = declare_config(self, ForearmIkParams)
        reject_unknown_parameters(self)
        self.commander = ForearmCommander(self.params)
        self.pub = self.create_publisher(JointState, topics.JOINT_COMMANDS, reliable())
        self.forward = ForwardCommandOutput(self, ARM_JOINT_NAMES)
        self.halted = False
        self.halts = 0
        self.status = NodeStatus(self, values=lambda: {
            "stale_halts": self.halts, "halted": self.halted})
        subscribe(self, JointState, topics.TILT, self.status.timed(topics.TILT, self.on_tilt), reliable(),
                  on_matched=self.status.matched)
        subscribe(self, PoseStamped, topics.FOREARM_REFERENCE, self.on_reference, reliable(),
                  on_matched=self.status.matched)
        if self.params.stale.timeout_s > 0.0:
            self.create_timer(self.params.stale.check_period_s, self.check_stale)

    def check_stale(self) -> None:
        now = self.get_clock().now()
        if not self.commander.is_stale(now.nanoseconds * 1e-9):
            return
        if not self.halted:
            self.halted = True
            self.halts += 1
            self.status.set(WARN, "tilt command stale: levelling the forearm")
            self.get_logger().warning(
                f"tilt command stale (older than {self.params.stale.timeout_s:g} s): "
                f"levelling the forearm until a fresh one comes")
        try:
            q = self.commander.level(now.nanoseconds * 1e-9)
        except InputError as exc:  # a reference out of reach with the forearm level: hold
            self.status.rejects.reject("forearm_ik", Rejection(exc, "holding"))
            q = self.commander.q
        self.publish_command(now.to_msg(), q)

    def on_reference(self, msg: PoseStamped) -> None:
        self.status.count(topics.FOREARM_REFERENCE)
        p = msg.pose.position
        try:
            self.commander.set_reference(np.array([p.x, p.y, p.z]))
        except InputError as exc:
            self.status.rejects.reject(topics.FOREARM_REFERENCE,
                                       Rejection(exc, "previous reference kept"))

    def on_tilt(self, msg: JointState) -> None:
        self.status.count(topics.TILT)
        try:
            alpha, roll, stamp_s = read_tilt_message(msg)
            answer = self.commander.answer(alpha, stamp_s, roll)
        except InputError as exc:  # not one forearm_tilt position: the rule of a rejected tilt
            answer = CommandAnswer(self.commander.q, Rejection(exc, LAST_VALID_REPEATED))
        if answer.rejected is not None:
            self.status.reject(topics.TILT, answer.rejected, "tilt")
        else:
            if self.halted:
                self.halted = False
                self.get_logger().info("fresh tilt command: resumed")
            self.status.set(OK, "following the tilt command")
        self.publish_command(msg.header.stamp, answer.positions)

    def publish_command(self, stamp, q) -> None:
        self.pub.publish(joint_state_message(stamp, ARM_JOINT_NAMES, q))
        self.forward.publish(q)


def main(args=None) -> int:
    return spin_node(ForearmIkNode, "forearm_ik", args)


if __name__ == "__main__":
    sys.exit(main())
