"""ROS 2 node ``pad_ik``: pad velocity commands -> joint commands for paper 001's robot
(tactile_servo.core.pad.pad_ik: pinocchio on the pad robot's URDF).

Subscribes ``joint_states`` (sensor_msgs/JointState: the first one anchors the pad's target pose)
and ``pad/cmd_twist`` (geometry_msgs/TwistStamped, frame ``world`` or empty: ``linear.y``,
``linear.z`` [m/s], ``angular.x`` [rad/s] of the pad face; the other components must be 0: this
robot cannot move along them). Publishes ``joint_commands`` (sensor_msgs/JointState, pad_y,
pad_z, pad_roll) once per twist, stamped with the twist's stamp (the simulator's lockstep waits
for it), within the URDF's position and velocity limits; with ``forward_command.topic``, the same
positions also as std_msgs/Float64MultiArray in ``forward_command.joints`` order (a ros2_control
``forward_command_controller``).

A twist that is not finite, asks for a motion the robot does not have, or comes before any
joint state is rejected naming the field; the last valid command is published again.

With ``max_lead`` the target stays within that of the measured face pose: each twist is
answered with the joint state of its own stamp (the frame it answers), held until the next
joint state arrives if that one is not in yet (in lockstep it is the twist's own frame's: the
next frame waits for the answer), else with the newest one before it, so that the graph
answers as the in-process loop does whichever of the two arrives first.
"""
from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from tactile_servo.core.commands import LAST_VALID_REPEATED, CommandAnswer
from tactile_servo.core.errors import InputError, Rejection
from tactile_servo.core.pad.pad_ik import PadCommander
from tactile_servo.core.robot import PAD_JOINT_NAMES
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import OK, from_time, joint_state_message, read_pad_twist
from tactile_servo.ros.forward_command import ForwardCommandOutput
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.node_status import NodeStatus
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.qos import reliable
from tactile_servo.spec.pad_nodes import PadIkParams

__all__ = ["PadIkNode", "PadIkParams", "main"]

STILL_WAITING = "still waiting"  # a joint state the IK cannot start from


class PadIkNode(Node):
    def __init__(self, **kwargs):
        super().__init__("pad_ik", **kwargs)
        self.params: PadIkParams = declare_config(self, PadIkParams)
        reject_unknown_parameters(self)
        self.commander = PadCommander(self.params)
        self.status = NodeStatus(self)
        self.pub = self.create_publisher(JointState, topics.JOINT_COMMANDS, reliable())
        self.forward = ForwardCommandOutput(self, PAD_JOINT_NAMES)
        self._states: list[tuple[float, np.ndarray]] = []  # (stamp, joints), the newest few
        self._waiting: list[TwistStamped] = []  # twists whose frame's joint state is not in
        self._tracking = any(v > 0 for v in self.params.max_lead)
        # joint_states first: in one executor its first message is taken before a twist
        subscribe(self, JointState, topics.JOINT_STATES, self.on_joint_states, reliable(),
                  on_matched=self.status.matched)
        subscribe(self, TwistStamped, topics.PAD_TWIST, self.on_twist, reliable(),
                  on_matched=self.status.matched)

    def on_joint_states(self, msg: JointState) -> None:
        if self.commander.started and not self._tracking:
            return
        try:
            index = [list(msg.name).index(n) for n in PAD_JOINT_NAMES]
            q = np.array(msg.position, dtype=float)[index]
        except (ValueError, IndexError):
            if self.commander.started:
                return  # another robot's joint state: not the pad's
            error = InputError("name", f"needs {list(PAD_JOINT_NAMES)}, got {list(msg.name)}")
            self.status.rejects.reject(topics.JOINT_STATES, Rejection(error, STILL_WAITING))
            return
        if self._tracking:
            self._states = self._states[-(self.KEPT - 1):] + [(from_time(msg.header.stamp), q)]
        if self.commander.started:
            # a held twist is answered by the next joint state whatever its stamp: in lockstep
            # that is its own frame's (the next frame waits for this answer), else the newest
            waiting, self._waiting = self._waiting, []
            for t in waiting:
                self._answer(t)
            return
        try:
            self.commander.start(q)
        except InputError as exc:
            self.status.rejects.reject(topics.JOINT_STATES, Rejection(exc, STILL_WAITING))

    KEPT = 8  # joint states kept for twists to come

    def on_twist(self, msg: TwistStamped) -> None:
        self.status.count(topics.PAD_TWIST)
        stamp = from_time(msg.header.stamp)
        if self._tracking and self.commander.started and \
                (not self._states or self._states[-1][0] < stamp):
            self._waiting.append(msg)  # its frame's joint state is still on its way
            if len(self._waiting) > self.KEPT:  # joint states stopped: answer the oldest
                self._answer(self._waiting.pop(0))
            return
        self._answer(msg)

    def _answer(self, msg: TwistStamped) -> None:
        if self._tracking and self._states:
            stamp = from_time(msg.header.stamp)
            before = [q for t, q in self._states if t <= stamp]
            self.commander.track(before[-1] if before else self._states[-1][1])
        try:
            answer = self.commander.answer(read_pad_twist(msg), from_time(msg.header.stamp))
        except InputError as exc:  # a motion this robot does not have: as a rejected command
            answer = CommandAnswer(self.commander.q, Rejection(exc, LAST_VALID_REPEATED))
        if answer.rejected is not None:
            self.status.reject(topics.PAD_TWIST, answer.rejected, "twist")
        else:
            self.status.set(OK, "following the pad twist")
        if answer.positions is None:
            return  # nothing to repeat before the first joint state
        self.pub.publish(joint_state_message(msg.header.stamp, PAD_JOINT_NAMES,
                                             answer.positions))
        self.forward.publish(answer.positions)


def main(args=None) -> int:
    return spin_node(PadIkNode, "pad_ik", args)


if __name__ == "__main__":
    sys.exit(main())
