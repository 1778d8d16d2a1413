"""ROS 2 node ``ball_pid_controller``: the two-axis incremental PID (core.ball.pid), the
baseline of the two-dimensional servo.

Subscribes ``tactile/features`` (nav_msgs/Odometry from tactile_features with ``dimensions:
2``). Publishes, once per feature message, ``controller/forearm_tilt`` (sensor_msgs/JointState,
joints ``forearm_tilt`` and ``forearm_roll_tilt``: positions [rad], velocities [rad/s]) stamped
with the feature's stamp, always finite and within each axis' limit. A feature message with
NaN/inf values or a stamp that does not increase is rejected (error naming the field) and the
last command is repeated. ``pid.excitation_along`` / ``_across`` add a PRBS per axis (the
two-input DDMPC's data collection).
"""
from __future__ import annotations

import sys

from tactile_servo.nodes.tilt_controller import TiltControllerNode
from tactile_servo.ros.node_main import spin_node
from tactile_servo.spec.ball_nodes import BallPidControllerParams, ball_pid_servo

__all__ = ["BallPidControllerNode", "BallPidControllerParams", "main"]


class BallPidControllerNode(TiltControllerNode):
    def __init__(self, **kwargs):
        super().__init__("ball_pid_controller", BallPidControllerParams, **kwargs)
        self.start(ball_pid_servo(self.params))

    def retune(self, params: BallPidControllerParams) -> None:
        self.servo.retune(params.pid)


def main(args=None) -> int:
    return spin_node(BallPidControllerNode, "ball_pid_controller", args)


if __name__ == "__main__":
    sys.exit(main())
