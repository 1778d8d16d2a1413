"""ROS 2 node ``pid_controller``: the incremental PID baseline (tactile_servo.core.bottle.pid).

Subscribes ``tactile/features`` (nav_msgs/Odometry from tactile_features). Publishes, once per
feature message, ``controller/forearm_tilt`` (sensor_msgs/JointState with the single virtual
joint ``forearm_tilt``: ``position`` = alpha [rad], ``velocity`` = its rate [rad/s]) stamped with
the feature's stamp. With ``servo.sample_every`` > 1 the PID runs at a reduced rate and holds
its command in between; ``excitation`` adds a PRBS (data collection for the DDMPC). The command
is always finite and within +-``pid.alpha_limit_rad``; a feature
message with NaN/inf values or a stamp that does not increase is rejected (error naming the field)
and the last command is repeated.
"""
from __future__ import annotations

import sys

from tactile_servo.nodes.tilt_controller import TiltControllerNode
from tactile_servo.ros.node_main import spin_node
from tactile_servo.spec.bottle_nodes import PidControllerParams, pid_servo

__all__ = ["PidControllerNode", "PidControllerParams", "main"]


class PidControllerNode(TiltControllerNode):
    def __init__(self, **kwargs):
        super().__init__("pid_controller", PidControllerParams, **kwargs)
        self.start(pid_servo(self.params))

    def retune(self, params: PidControllerParams) -> None:
        self.servo.retune(params.pid)


def main(args=None) -> int:
    return spin_node(PidControllerNode, "pid_controller", args)


if __name__ == "__main__":
    sys.exit(main())
