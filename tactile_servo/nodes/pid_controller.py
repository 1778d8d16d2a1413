"""ROS 2 node ``pid_controller``: the incremental PID baseline (tactile_servo.core.pid).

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
from dataclasses import dataclass, field

from tactile_servo.core.excitation import ExcitationConfig
from tactile_servo.core.pid import PidConfig, PidServo, PidServoConfig
from tactile_servo.ros.messages import FeatureSample
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.tilt_controller import TiltControllerNode


@dataclass
class PidControllerParams:
    pid: PidConfig = field(default_factory=PidConfig)
    servo: PidServoConfig = field(default_factory=PidServoConfig)
    # PRBS added to the command: the DDMPC's data collection (bottle_ddmpc_collect.yaml)
    excitation: ExcitationConfig = field(default_factory=ExcitationConfig)


class PidControllerNode(TiltControllerNode):
    def __init__(self, **kwargs):
        super().__init__("pid_controller", PidControllerParams, **kwargs)
        self.servo = PidServo(self.params.pid, self.params.servo, self.params.excitation)
        self.start()

    @property
    def alpha(self) -> float:
        return self.servo.alpha

    def control(self, sample: FeatureSample, stamp_msg) -> float:
        return self.servo.update(sample.in_contact, sample.position_m, sample.velocity_m_s,
                                 sample.stamp_s)


def main(args=None) -> int:
    return spin_node(PidControllerNode, "pid_controller", args)


if __name__ == "__main__":
    sys.exit(main())
