"""Paper 001's conventional tactile Jacobian: one fixed matrix fitted by least squares over a
whole teach run (section I and Fig. 2; section III-C: it "needs a large amount of data"). No ROS.

``tactile-servo fit-jacobian`` reads a demonstration (the teach run's images and the stages'
measured poses) and solves eq. (19)-(20), ``J_t^T = R^+ P``, over the pose and image changes
between steps ``lag`` apart along the whole traverse. The teach run moves along y only, so only
the y column is identifiable from it (its z and roll changes are the stages' jitter); the z and
roll columns are taken from a probe Jacobian (``--columns-from``, the start region's), so that
the baseline can correct depth and roll as the dynamic estimate does. The result is what the
fixed-Jacobian servo (``update_jacobian: false``) holds for the whole run.

With ``--window-m`` it fits a probe pass instead (``config/experiments/jacobian_probe_path_*``:
the teach motion with z and roll dithers) into one Jacobian per window of the path
(:func:`tactile_servo.core.pad.path_jacobian.fit_path_jacobian`): the servo's prior along the
path (``path_jacobian_file``) and the per-window fixed Jacobians of Fig. 2.
"""
from __future__ import annotations

import argparse

import numpy as np

from tactile_servo.core.pad.jacobian_servo import Demonstration
from tactile_servo.core.pad.pad_ik import PadIk, PadIkConfig
from tactile_servo.core.pad.path_jacobian import PathJacobian, fit_path_jacobian
from tactile_servo.core.pad.tactile_jacobian import JacobianFile, initial_jacobian
from tactile_servo.core.robot import pad_urdf_path
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.arguments import COUNT_OR_ZERO, METRES

__all__ = ["fit_teach_jacobian", "fit_probe_pass", "add_arguments", "main"]


def fit_teach_jacobian(demo: Demonstration, columns_from: JacobianFile, lag: int = 10,
                       source: str = "") -> JacobianFile:
    """The y column by least squares over every pair of steps ``lag`` apart (eq. 20 with
    N = steps - lag motions), the z and roll columns of ``columns_from``."""
    if not 1 <= lag < demo.steps:
        raise ValueError(f"lag {lag} must be within 1 .. {demo.steps - 1} steps")
    pose = face_poses(demo)
    images = demo.images.reshape(demo.steps, -1).astype(float)
    dr = pose[lag:, :1] - pose[:-lag, :1]
    dp = images[lag:] - images[:-lag]
    J_y = initial_jacobian(dr, dp)
    J = columns_from.J.copy()
    J[:, :1] = J_y
    return JacobianFile(J, "y: teach run, z and roll: " + columns_from.dofs,
                        source or f"fit-jacobian: {dr.shape[0]} motions of {lag} steps over "
                                  f"{demo.source}; z, roll from {columns_from.source}")


def face_poses(demo: Demonstration) -> np.ndarray:
    """(steps, 3) the face's pose (y, z, roll) at each step's taught joints."""
    ik = PadIk(pad_urdf_path(), PadIkConfig())
    return np.array([ik.pose(q) for q in demo.taught_poses])


def fit_probe_pass(demo: Demonstration, half_window_m: float,
                   spacing_m: float) -> PathJacobian:
    """One Jacobian per window of a probe pass (its images and the face's poses)."""
    return fit_path_jacobian(demo.images, face_poses(demo), half_window_m, spacing_m,
                             f"fit-jacobian --window-m {half_window_m:g}: windows every "
                             f"{spacing_m:g} m over {demo.source}")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("demonstration", help="a teach run's demonstration (.npz; relative: "
                                              "config/)")
    parser.add_argument("--columns-from", default="jacobians/start_region_all.npz",
                        help="the z and roll columns' Jacobian (default: the start region's "
                             "probes)")
    parser.add_argument("--lag", type=COUNT_OR_ZERO, default=10,
                        help="steps between the two ends of each motion (default 10: 1 mm "
                             "at the teach speed, well above the read-out noise)")
    parser.add_argument("--window-m", type=METRES, default=None,
                        help="fit a probe pass per window: the half width along y [m] "
                             "(default: one Jacobian over the whole run)")
    parser.add_argument("--spacing-m", type=METRES, default=0.0005,
                        help="with --window-m: a window every this along y [m] "
                             "(default 0.5 mm)")
    parser.add_argument("--out", required=True, help="the .npz to write")


def main(args: argparse.Namespace) -> int:
    demo = Demonstration.load(resolve_config_path(args.demonstration))
    if args.window_m is not None:
        path = fit_probe_pass(demo, args.window_m, args.spacing_m)
        path.save(args.out)
        print(f"wrote {args.out}: {path.J.shape[0]} windows over "
              f"{path.along_m[-1] * 1e3:.1f} mm; {path.source}")
        return 0
    probes = JacobianFile.load(resolve_config_path(args.columns_from))
    result = fit_teach_jacobian(demo, probes, args.lag)
    result.save(args.out)
    cos = float(result.J[:, 0] @ probes.J[:, 0] / (np.linalg.norm(result.J[:, 0])
                                                    * np.linalg.norm(probes.J[:, 0])))
    print(f"wrote {args.out}: y column norm {np.linalg.norm(result.J[:, 0]):.4g} kPa/m "
          f"(the probes' {np.linalg.norm(probes.J[:, 0]):.4g}, cosine {cos:.3f}); "
          f"{result.source}")
    return 0
