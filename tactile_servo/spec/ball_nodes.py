"""The ball's controller nodes (two-dimensional servoing beyond paper 000): each one's
parameters and the core servo it wraps, built in one place for the nodes and the in-process
driver. No ROS. The world, the features and the IK are the bottle's nodes
(:mod:`tactile_servo.spec.bottle_nodes`) with two-dimensional settings.

* ``ball_pid_controller``: :class:`BallPidControllerParams` -> ``core.ball.pid.BallPidServo``
* ``ball_ddmpc_controller``: :class:`BallDdmpcControllerParams` ->
  ``core.ball.ddmpc_servo.BallDdmpcServo``
"""
from __future__ import annotations

from dataclasses import dataclass, field

from tactile_servo.core.ball.ddmpc_servo import BallDdmpcServo, BallDdmpcServoConfig
from tactile_servo.core.ball.pid import BallPidConfig, BallPidServo
from tactile_servo.core.bottle.ddmpc import DatasetError
from tactile_servo.core.bottle.servo import FeatureInputConfig
from tactile_servo.core.config import ConfigError, param
from tactile_servo.spec.bottle_nodes import load_dataset

__all__ = ["BallPidControllerParams", "BallDdmpcControllerParams", "ball_pid_servo",
           "ball_ddmpc_servo", "BALL_TILT_CONTROLLERS"]


@dataclass
class BallPidControllerParams:
    input: FeatureInputConfig = field(default_factory=FeatureInputConfig)
    pid: BallPidConfig = field(default_factory=BallPidConfig)


@dataclass
class BallDdmpcControllerParams:
    dataset_file: str = param("datasets/ball_ddmpc.npz", "two-input dataset from `tactile-servo "
                              "dataset` (.npz); relative: from the working directory, else the "
                              "package's config folder")
    input: FeatureInputConfig = field(default_factory=FeatureInputConfig)
    controller: BallDdmpcServoConfig = field(default_factory=BallDdmpcServoConfig)


def ball_pid_servo(params: BallPidControllerParams) -> BallPidServo:
    return BallPidServo(params.pid)


def ball_ddmpc_servo(params: BallDdmpcControllerParams) -> BallDdmpcServo:
    """The two-input DDMPC on its dataset; ConfigError names the parameter that does not fit."""
    dataset = load_dataset(params.dataset_file)
    try:
        return BallDdmpcServo(dataset, params.controller)
    except DatasetError as e:
        raise ConfigError("dataset_file", params.dataset_file, str(e)) from e
    except ConfigError as e:
        raise e.with_prefix("controller.ddmpc.") from e


# tilt-controller node name -> (its parameters, how its servo is built)
BALL_TILT_CONTROLLERS = {
    "ball_pid_controller": (BallPidControllerParams, ball_pid_servo),
    "ball_ddmpc_controller": (BallDdmpcControllerParams, ball_ddmpc_servo),
}
