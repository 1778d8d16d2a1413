"""Paper 000's nodes: each one's parameters and the core object it wraps, built in one place for
the nodes and the in-process driver (so a run in process equals the graph's). No ROS.

* ``tactile_features``: :class:`TactileFeaturesParams` ->
  ``core.bottle.feature_pipeline.FeaturePipeline``
* ``pid_controller``: :class:`PidControllerParams` -> ``core.bottle.pid.PidServo``
* ``ddmpc_controller``: :class:`DdmpcControllerParams` -> ``core.bottle.ddmpc_servo.DdmpcServo``
  (either behind ``core.bottle.servo.TiltController``: :func:`tilt_controller`)
* ``forearm_ik``: :class:`ForearmIkParams` -> ``core.bottle.forearm_ik.ForearmCommander``
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from tactile_servo.core.bottle.ddmpc import Dataset, DatasetError
from tactile_servo.core.bottle.ddmpc_servo import DdmpcServo, DdmpcServoConfig
from tactile_servo.core.bottle.excitation import ExcitationConfig
from tactile_servo.core.bottle.feature_pipeline import FeaturePipeline
from tactile_servo.core.bottle.features import ContactExtractor, FeatureConfig
from tactile_servo.core.bottle.forearm_ik import ForearmCommanderConfig
from tactile_servo.core.bottle.pid import PidConfig, PidServo, PidServoConfig
from tactile_servo.core.bottle.servo import (FeatureGate, FeatureInputConfig, TiltController,
                                             TiltServo)
from tactile_servo.core.bottle.velocity import VelocityFilterConfig
from tactile_servo.core.commands import ForwardCommandConfig
from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.errors import InputError
from tactile_servo.core.skin_layout import LayoutError, LayoutPoints, SkinCalibration, SkinLayout
from tactile_servo.spec.files import load_named_file

__all__ = ["TactileFeaturesParams", "PidControllerParams", "DdmpcControllerParams",
           "ForearmIkParams", "load_skin_layout", "calibration_from_points", "feature_pipeline",
           "feature_gate", "tilt_controller", "pid_servo", "ddmpc_servo", "load_dataset",
           "TILT_CONTROLLERS"]


@dataclass
class TactileFeaturesParams:
    layout_file: str = param("skin/forearm_layout.yaml", "the tactel matrix (shape, pitch): the "
                             "same file the skin uses (relative: config/); calibrated positions, "
                             "dead tactels and row timing come from the latched skin/layout")
    max_frames_before_layout: int = param(300, "frames kept while skin/layout has not arrived "
                                          "(older ones are dropped and counted)", low=0,
                                          high=100000, integer=True)
    dimensions: int = param(1, "1: the contact along the skin and its velocity (paper 000); 2: "
                            "also its velocity across (twist.twist.linear.y), the lateral "
                            "position held without contact", choices=(1, 2), integer=True)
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


@dataclass
class ForearmIkParams(ForearmCommanderConfig):
    """The ``forearm_ik`` node's parameters: the commander's, and a ros2_control output."""

    forward_command: ForwardCommandConfig = field(default_factory=ForwardCommandConfig)


def load_skin_layout(layout_file: str) -> SkinLayout:
    return load_named_file(SkinLayout.load, layout_file, "layout_file", "layout file",
                           (LayoutError,))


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
                           params.velocity, params.dimensions)


def feature_gate(params: PidControllerParams | DdmpcControllerParams) -> FeatureGate:
    """The gate a tilt controller admits its feature samples through."""
    return FeatureGate(params.input.max_gap_s)


def tilt_controller(params: PidControllerParams | DdmpcControllerParams,
                    servo: TiltServo) -> TiltController:
    """A controller node's core: ``servo`` behind the node's feature gate and input rules."""
    return TiltController(servo, feature_gate(params))


def pid_servo(params: PidControllerParams) -> PidServo:
    return PidServo(params.pid, params.servo, params.excitation)


def load_dataset(path_param: str) -> Dataset:
    return load_named_file(Dataset.load, path_param, "dataset_file", "dataset", (DatasetError,))


def ddmpc_servo(params: DdmpcControllerParams) -> DdmpcServo:
    """The DDMPC servo on its dataset; ConfigError names the parameter that does not fit."""
    dataset = load_dataset(params.dataset_file)
    try:
        return DdmpcServo(dataset, params.controller)
    except DatasetError as e:
        raise ConfigError("dataset_file", params.dataset_file, str(e)) from e
    except ConfigError as e:  # the core names fields of DdmpcConfig
        raise e.with_prefix("controller.ddmpc.") from e


# tilt-controller node name -> (its parameters, how its servo is built)
TILT_CONTROLLERS: dict[str, tuple[type, Callable[..., TiltServo]]] = {
    "pid_controller": (PidControllerParams, pid_servo),
    "ddmpc_controller": (DdmpcControllerParams, ddmpc_servo),
}
