"""Paper 001's nodes: each one's parameters and the core object it wraps, built in one place for
the nodes and the in-process driver. No ROS.

* ``jacobian_servo``: :class:`JacobianServoParams` -> ``core.pad.jacobian_servo.JacobianServo``
* ``pad_teacher``: :class:`PadTeacherParams` -> ``core.pad.teach_motion.TeachMotion``
* ``pad_ik``: :class:`PadIkParams` -> ``core.pad.pad_ik.PadCommander``
"""
from __future__ import annotations

from dataclasses import dataclass, field

from tactile_servo.core.commands import ForwardCommandConfig
from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.pad.jacobian_servo import (Demonstration, DemonstrationError,
                                                   JacobianServo, JacobianServoConfig)
from tactile_servo.core.pad.pad_ik import PadCommanderConfig
from tactile_servo.core.pad.path_jacobian import PathJacobian
from tactile_servo.core.pad.tactile_jacobian import JacobianError, JacobianFile
from tactile_servo.core.pad.teach_motion import TeachMotionConfig
from tactile_servo.spec.files import load_named_file

__all__ = ["JacobianServoParams", "PadTeacherParams", "PadIkParams", "load_demonstration",
           "load_initial_jacobian", "load_path_jacobian", "jacobian_servo"]


@dataclass
class JacobianServoParams:
    demonstration_file: str = param("demonstrations/object1.npz", "the taught sequence of "
                                    "pressure images (.npz, from a teach run); relative: from "
                                    "the working directory, else the package's config folder")
    jacobian_file: str = param("jacobians/start_region_all.npz", "the initial Jacobian (.npz, "
                               "from `tactile-servo probe-jacobian`), the same for every object "
                               "that shares the starting region")
    path_jacobian_file: str = param("", "beyond the paper: a Jacobian per window of the taught "
                                    "path (.npz, `tactile-servo fit-jacobian --window-m` of a "
                                    "probe pass), the estimate's prior at the desired step, the "
                                    "update (eq. 11-12) correcting it; '': none")
    servo: JacobianServoConfig = field(default_factory=JacobianServoConfig)


@dataclass
class PadTeacherParams:
    motion: TeachMotionConfig = field(default_factory=TeachMotionConfig)


@dataclass
class PadIkParams(PadCommanderConfig):
    """The ``pad_ik`` node's parameters: the commander's, and a ros2_control output."""

    forward_command: ForwardCommandConfig = field(default_factory=ForwardCommandConfig)


def load_demonstration(path_param: str) -> Demonstration:
    return load_named_file(Demonstration.load, path_param, "demonstration_file",
                           "demonstration", (DemonstrationError,))


def load_initial_jacobian(path_param: str) -> JacobianFile:
    return load_named_file(JacobianFile.load, path_param, "jacobian_file", "Jacobian",
                           (JacobianError,))


def load_path_jacobian(path_param: str) -> PathJacobian:
    return load_named_file(PathJacobian.load, path_param, "path_jacobian_file",
                           "path Jacobian", (JacobianError,))


def jacobian_servo(params: JacobianServoParams) -> JacobianServo:
    """The servo on its demonstration and initial Jacobian; ConfigError names the parameter
    that does not fit (a demonstration of another pad size than the Jacobian's)."""
    demo = load_demonstration(params.demonstration_file)
    jac = load_initial_jacobian(params.jacobian_file)
    path = load_path_jacobian(params.path_jacobian_file) if params.path_jacobian_file else None
    try:
        return JacobianServo(jac.J, demo, params.servo, path)
    except DemonstrationError as e:
        if e.field == "path_jacobian":
            raise ConfigError("path_jacobian_file", params.path_jacobian_file, str(e)) from e
        raise ConfigError("demonstration_file", params.demonstration_file, str(e)) from e
    except ConfigError as e:
        raise e.with_prefix("servo.") from e
