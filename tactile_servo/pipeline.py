"""The core objects each node wraps, built from that node's parameters. No rclpy.

One pipeline, several drivers: the nodes (``tactile_servo.nodes``) and the in-process loop
(``sim_bridge.in_process``) both build their features, controller and IK here, from the same
parameter dataclasses, so a run in process equals the graph's.

* ``tactile_features``: :class:`TactileFeaturesParams` -> ``core.features.FeaturePipeline``
* ``pid_controller``: :class:`PidControllerParams` -> ``core.pid.PidServo``
* ``ddmpc_controller``: :class:`DdmpcControllerParams` -> ``core.ddmpc_servo.DdmpcServo``
* ``forearm_ik``: :data:`ForearmIkParams` -> ``core.ik.ForearmCommander``
* ``jacobian_servo``: :class:`JacobianServoParams` -> ``core.jacobian_servo.JacobianServo``
* ``pad_teacher``: :class:`PadTeacherParams` -> ``core.teach_motion.TeachMotion``
* ``pad_ik``: :data:`PadIkParams` -> ``core.pad_ik.PadCommander``
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.ddmpc import Dataset, DatasetError
from tactile_servo.core.ddmpc_servo import DdmpcServo, DdmpcServoConfig
from tactile_servo.core.excitation import ExcitationConfig
from tactile_servo.core.features import (ContactExtractor, FeatureConfig, FeaturePipeline,
                                         VelocityFilterConfig)
from tactile_servo.core.ik import ForearmCommanderConfig
from tactile_servo.core.jacobian_servo import (Demonstration, DemonstrationError, JacobianServo,
                                               JacobianServoConfig, PadServoOutput)
from tactile_servo.core.pad_ik import PadCommanderConfig
from tactile_servo.core.tactile_jacobian import JacobianError, JacobianFile
from tactile_servo.core.teach_motion import TeachMotionConfig
from tactile_servo.core.pid import PidConfig, PidServo, PidServoConfig
from tactile_servo.core.servo import FeatureGate, FeatureInputConfig, TiltServo
from tactile_servo.core.errors import InputError
from tactile_servo.core.skin_layout import LayoutError, LayoutPoints, SkinCalibration, SkinLayout
from tactile_servo.paths import resolve_config_path

__all__ = ["TactileFeaturesParams", "PidControllerParams", "DdmpcControllerParams",
           "ForearmIkParams", "load_skin_layout", "calibration_from_points", "feature_pipeline",
           "feature_gate", "pid_servo", "ddmpc_servo", "load_dataset", "ddmpc_status_values", "TILT_CONTROLLERS",
           "JacobianServoParams", "PadTeacherParams", "PadIkParams", "load_demonstration",
           "load_initial_jacobian", "jacobian_servo", "jacobian_status_values"]


@dataclass
class TactileFeaturesParams:
    layout_file: str = param("skin/forearm_layout.yaml", "the tactel matrix (shape, pitch): the "
                             "same file the skin uses (relative: config/); calibrated positions, "
                             "dead tactels and row timing come from the latched skin/layout")
    max_frames_before_layout: int = param(300, "frames kept while skin/layout has not arrived "
                                          "(older ones are dropped and counted)", low=0,
                                          high=100000, integer=True)
    features: FeatureConfig = field(default_factory=FeatureConfig)
    velocity: VelocityFilterConfig = field(default_factory=VelocityFilterConfig)


@dataclass
class PidControllerParams:
    input: FeatureInputConfig = field(default_factory=FeatureInputConfig)
    pid: PidConfig = field(default_factory=PidConfig)
    servo: PidServoConfig = field(default_factory=PidServoConfig)
    # PRBS added to the command: the DDMPC's data collection (bottle_ddmpc_collect.yaml)
    excitation: ExcitationConfig = field(default_factory=ExcitationConfig)


@dataclass
class DdmpcControllerParams:
    dataset_file: str = param("datasets/bottle_ddmpc.npz", "dataset from `tactile-servo "
                              "dataset` (.npz); relative: from the working directory, else the "
                              "package's config folder")
    publish_prediction: bool = param(True, "publish the predicted contact and planned tilt")
    prediction_every: int = param(10, "publish them at every k-th solve (10: 15 Hz at 150 Hz "
                                  "control; they are for looking at, and 50 poses per solve "
                                  "cost more than the solve)", low=1, high=100000, integer=True)
    input: FeatureInputConfig = field(default_factory=FeatureInputConfig)
    controller: DdmpcServoConfig = field(default_factory=DdmpcServoConfig)


ForearmIkParams = ForearmCommanderConfig


@dataclass
class JacobianServoParams:
    demonstration_file: str = param("demonstrations/object1.npz", "the taught sequence of "
                                    "pressure images (.npz, from a teach run); relative: from "
                                    "the working directory, else the package's config folder")
    jacobian_file: str = param("jacobians/start_region_all.npz", "the initial Jacobian (.npz, "
                               "from `tactile-servo probe-jacobian`), the same for every object "
                               "that shares the starting region")
    servo: JacobianServoConfig = field(default_factory=JacobianServoConfig)


@dataclass
class PadTeacherParams:
    motion: TeachMotionConfig = field(default_factory=TeachMotionConfig)


PadIkParams = PadCommanderConfig


def load_skin_layout(layout_file: str) -> SkinLayout:
    try:
        return SkinLayout.load(resolve_config_path(layout_file))
    except (LayoutError, FileNotFoundError) as exc:
        raise ConfigError("layout_file", layout_file, f"a readable layout file ({exc})") from exc


def calibration_from_points(layout: SkinLayout, points: LayoutPoints) -> tuple[SkinCalibration,
                                                                              np.ndarray]:
    """(calibration, row sample offsets) from the layout message's points, for the matrix
    ``layout``; InputError names the message field that does not fit."""
    rows, cols = layout.cell_index
    if len(points.rows) != layout.count:
        raise InputError("width", f"{len(points.rows)} tactels, layout '{layout.name}' has "
                                  f"{layout.count}")
    if not (np.array_equal(points.rows, rows) and np.array_equal(points.cols, cols)):
        raise InputError("data", f"row/col of the tactels differ from layout '{layout.name}'")
    return SkinCalibration(layout, points.positions_m, points.dead), points.sample_offsets_s


def feature_pipeline(params: TactileFeaturesParams, calibration: SkinCalibration,
                     sample_offsets_s: np.ndarray) -> FeaturePipeline:
    """The features of a skin whose calibration and row sample offsets are known (from the
    ``skin/layout`` message in the node, from the simulator in process)."""
    return FeaturePipeline(ContactExtractor(calibration, params.features, sample_offsets_s),
                           params.velocity)


def feature_gate(params: PidControllerParams | DdmpcControllerParams) -> FeatureGate:
    """The gate a tilt controller admits its feature samples through."""
    return FeatureGate(params.input.max_gap_s)


def pid_servo(params: PidControllerParams) -> PidServo:
    return PidServo(params.pid, params.servo, params.excitation)


def load_dataset(path_param: str) -> Dataset:
    try:
        return Dataset.load(resolve_config_path(path_param))
    except (DatasetError, FileNotFoundError) as e:
        raise ConfigError("dataset_file", path_param, f"a readable dataset ({e})") from e


def ddmpc_servo(params: DdmpcControllerParams) -> DdmpcServo:
    """The DDMPC servo on its dataset; ConfigError names the parameter that does not fit."""
    dataset = load_dataset(params.dataset_file)
    try:
        return DdmpcServo(dataset, params.controller)
    except DatasetError as e:
        raise ConfigError("dataset_file", params.dataset_file, str(e)) from e
    except ConfigError as e:  # the core names fields of DdmpcConfig
        raise e.with_prefix("controller.ddmpc.") from e


def ddmpc_status_values(step, alpha_rad: float, data_swaps: int) -> dict[str, str]:
    """The DDMPC's per-instant status as the ``controller/ddmpc_status`` key-values carry it
    (one writer: the node publishes it, the in-process loop records it)."""
    return {"status": step.status.value, "solver_status": step.solver_status,
            "ok": str(step.ok).lower(), "iterations": str(step.iterations),
            "solve_time_ms": f"{step.solve_time_s * 1e3:.4f}",
            "max_abs_sigma": f"{step.max_abs_sigma:.6g}",
            "slack_ratio": f"{step.slack_ratio:.6g}", "alpha_rad": f"{alpha_rad:.9g}",
            "data_swaps": str(data_swaps)}


def load_demonstration(path_param: str) -> Demonstration:
    try:
        return Demonstration.load(resolve_config_path(path_param))
    except (DemonstrationError, FileNotFoundError) as e:
        raise ConfigError("demonstration_file", path_param, f"a readable demonstration ({e})") \
            from e


def load_initial_jacobian(path_param: str) -> JacobianFile:
    try:
        return JacobianFile.load(resolve_config_path(path_param))
    except (JacobianError, FileNotFoundError) as e:
        raise ConfigError("jacobian_file", path_param, f"a readable Jacobian ({e})") from e


def jacobian_servo(params: JacobianServoParams) -> JacobianServo:
    """The servo on its demonstration and initial Jacobian; ConfigError names the parameter
    that does not fit (a demonstration of another pad size than the Jacobian's)."""
    demo = load_demonstration(params.demonstration_file)
    jac = load_initial_jacobian(params.jacobian_file)
    try:
        return JacobianServo(jac.J, demo, params.servo)
    except DemonstrationError as e:
        raise ConfigError("demonstration_file", params.demonstration_file, str(e)) from e
    except ConfigError as e:
        raise e.with_prefix("servo.") from e


def jacobian_status_values(out: PadServoOutput, steps_total: int) -> dict[str, str]:
    """The Jacobian servo's per-image status as ``controller/jacobian_status`` carries it (one
    writer: the node publishes it, the in-process loop records it)."""
    u = out.update
    return {"status": out.status.value, "step": str(out.step), "steps_total": str(steps_total),
            "ncc": f"{out.ncc:.6f}", "condition": f"{out.condition:.6g}",
            "update": u.status.value if u is not None else "NONE",
            "update_norm": f"{u.change_norm:.6g}" if u is not None else "0",
            "velocity": ",".join(f"{v:.9g}" for v in out.velocity), "message": out.message}


# tilt-controller node name -> (its parameters, how its servo is built)
TILT_CONTROLLERS: dict[str, tuple[type, Callable[..., TiltServo]]] = {
    "pid_controller": (PidControllerParams, pid_servo),
    "ddmpc_controller": (DdmpcControllerParams, ddmpc_servo),
}
