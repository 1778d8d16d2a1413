"""ROS 2 node ``pad_ik``: pad velocity commands -> joint commands for paper 001's robot
(tactile_servo.core.pad_ik: pinocchio on the pad robot's URDF).

Subscribes ``joint_states`` (sensor_msgs/JointState: the first one anchors the pad's target pose)
and ``pad/cmd_twist`` (geometry_msgs/TwistStamped, frame ``world`` or empty: ``linear.y``,
``linear.z`` [m/s], ``angular.x`` [rad/s] of the pad face; the other components must be 0: this
robot cannot move along them). Publishes ``joint_commands`` (sensor_msgs/JointState, pad_y,
pad_z, pad_roll) once per twist, stamped with the twist's stamp (the simulator's lockstep waits
for it), within the URDF's position and velocity limits.

A twist that is not finite, asks for a motion the robot does not have, or comes before any
joint state is rejected naming the field; the last valid command is published again.
"""
from __future__ import annotations

import math
import sys

import numpy as np
from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from tactile_servo.core.errors import InputError
from tactile_servo.core.pad_ik import PadCommander
from tactile_servo.core.robot import PAD_JOINT_NAMES
from tactile_servo.pipeline import PadIkParams
from tactile_servo.ros.messages import from_time
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.node_status import OK, WARN, NodeStatus
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.throttle import RejectLog

__all__ = ["PadIkNode", "PadIkParams", "main", "read_pad_twist"]


def read_pad_twist(msg: TwistStamped) -> np.ndarray:
    """(y_dot, z_dot, roll_dot) of a pad twist; InputError names a field this robot cannot
    follow."""
    if msg.header.frame_id not in ("", "world"):
        raise InputError("header.frame_id", f"'{msg.header.frame_id}' is not 'world'")
    t = msg.twist
    for name, value in (("twist.linear.x", t.linear.x), ("twist.angular.y", t.angular.y),
                        ("twist.angular.z", t.angular.z)):
        if value != 0.0:
            raise InputError(name, f"is {value}: the pad robot moves along y, z and rolls "
                                   f"about x only")
    v = np.array([t.linear.y, t.linear.z, t.angular.x])
    for name, value in zip(("twist.linear.y", "twist.linear.z", "twist.angular.x"), v):
        if not math.isfinite(value):
            raise InputError(name, f"{value} is not finite")
    return v


class PadIkNode(Node):
    def __init__(self, **kwargs):
        super().__init__("pad_ik", **kwargs)
        self.params: PadIkParams = declare_config(self, PadIkParams)
        reject_unknown_parameters(self)
        self.commander = PadCommander(self.params)
        self.rejects = RejectLog(self.get_logger())
        self.status = NodeStatus(self, self.rejects, lambda: {})
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(JointState, "joint_commands", qos)
        # joint_states first: in one executor its first message is taken before a twist
        subscribe(self, JointState, "joint_states", self.on_joint_states, qos)
        subscribe(self, TwistStamped, "pad/cmd_twist", self.on_twist, qos)

    def on_joint_states(self, msg: JointState) -> None:
        if self.commander.started:
            return
        try:
            index = [list(msg.name).index(n) for n in PAD_JOINT_NAMES]
            self.commander.start(np.array(msg.position)[index])
        except (ValueError, IndexError):
            self.rejects.reject("joint_states", "name", f"needs {list(PAD_JOINT_NAMES)}, got "
                                                        f"{list(msg.name)}", "still waiting")
        except InputError as exc:
            self.rejects.reject("joint_states", exc.field, str(exc), "still waiting")

    def on_twist(self, msg: TwistStamped) -> None:
        self.status.count("pad/cmd_twist")
        try:
            velocity = read_pad_twist(msg)
            q = self.commander.command(velocity, from_time(msg.header.stamp))
            self.status.set(OK, "following the pad twist")
        except InputError as exc:
            self.rejects.reject("pad/cmd_twist", exc.field, str(exc),
                                "last valid command repeated")
            self.status.set(WARN, f"rejected twist ({exc.field}): last valid command repeated")
            q = self.commander.q
            if q is None:
                return  # nothing to repeat before the first joint state
        out = JointState()
        out.header.stamp = msg.header.stamp
        out.name = list(PAD_JOINT_NAMES)
        out.position = q.tolist()
        self.pub.publish(out)


def main(args=None) -> int:
    return spin_node(PadIkNode, "pad_ik", args)


if __name__ == "__main__":
    sys.exit(main())
