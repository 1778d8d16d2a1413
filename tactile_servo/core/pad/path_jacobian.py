"""A tactile Jacobian per window of the taught path: the prior the servo's update corrects. No ROS.

Along a bead pattern the image's slope along y turns within a few millimetres (on object 2 the
demonstration's slope 5 mm from the start points against the start's, cosine -0.5), faster than
the online update (eq. 11-12) can follow from the servo's own motion, and where the pad stops
nothing is learnt at all. A teach run knows where it is along the path, so a **probe pass**
along it (the teach motion with small z and roll sine waves riding on it,
:class:`tactile_servo.core.pad.teach_motion.TeachMotionConfig` ``dither``) shows, in every
window, how the image changes with each DoF. Per window, eq. (19)-(20) as an affine fit:

    p_j = c_w + J_w (r_j - r_w),   j: the frames within ``half_window_m`` (along y) of r_w,

solved by least squares over the window's frames (``r``: the face's pose y, z, roll). The
servo takes the window of its desired step as the estimate's prior
(:class:`tactile_servo.core.pad.jacobian_servo.JacobianServo`); each window is also a fixed
Jacobian in its own right (paper 001's Fig. 2: the range it tracks against where it was taken).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactile_servo.core.pad.tactile_jacobian import JacobianError

__all__ = ["PathJacobian", "fit_path_jacobian"]


@dataclass
class PathJacobian:
    """Jacobians along the taught path: ``J[w]`` (n tactels x 3: y [kPa/m], z [kPa/m], roll
    [kPa/rad]) fitted around ``along_m[w]``, the distance along y from the taught start."""

    along_m: np.ndarray  # (windows,) increasing
    J: np.ndarray  # (windows, n, 3)
    source: str

    def __post_init__(self):
        self.along_m = np.asarray(self.along_m, dtype=float)
        self.J = np.asarray(self.J, dtype=float)
        if self.J.ndim != 3 or self.J.shape[2] != 3 or self.J.shape[0] != self.along_m.size \
                or self.J.shape[0] == 0:
            raise JacobianError("J", f"(windows, n, 3) with one window per along_m, got "
                                     f"{self.J.shape} for {self.along_m.size} windows")
        if not (np.all(np.isfinite(self.J)) and np.all(np.isfinite(self.along_m))):
            raise JacobianError("J", "non-finite values")
        if np.any(np.diff(self.along_m) <= 0):
            raise JacobianError("along_m", "the windows' places must increase")

    @property
    def tactels(self) -> int:
        return self.J.shape[1]

    def at(self, along_m: float) -> np.ndarray:
        """The Jacobian of the window nearest ``along_m`` (n x 3, a copy)."""
        return self.J[self.window(along_m)].copy()

    def window(self, along_m: float) -> int:
        k = int(np.searchsorted(self.along_m, along_m))
        if k == 0:
            return 0
        if k >= self.along_m.size:
            return self.along_m.size - 1
        return k if self.along_m[k] - along_m < along_m - self.along_m[k - 1] else k - 1

    def save(self, path: str | Path) -> None:
        np.savez_compressed(path, along_m=self.along_m, J=self.J, source=self.source)

    @classmethod
    def load(cls, path: str | Path) -> "PathJacobian":
        try:
            with np.load(path, allow_pickle=False) as f:
                return cls(f["along_m"], f["J"], str(f["source"]))
        except (OSError, KeyError, ValueError) as exc:
            raise JacobianError("file", f"cannot read a path Jacobian from {path}: "
                                        f"{exc}") from exc


def fit_path_jacobian(images: np.ndarray, poses: np.ndarray, half_window_m: float,
                      spacing_m: float, source: str = "") -> PathJacobian:
    """Fit one Jacobian per window from a probe pass: ``images`` (frames, n) and the face's
    ``poses`` (frames, 3: y, z, roll) along the path; windows every ``spacing_m`` from the
    first frame's y, each over the frames within ``half_window_m`` of its centre. A window
    whose motions do not span the three DoF raises JacobianError naming it."""
    images = np.asarray(images, dtype=float).reshape(len(images), -1)
    poses = np.asarray(poses, dtype=float)
    if poses.shape != (images.shape[0], 3):
        raise JacobianError("poses", f"({images.shape[0]}, 3) expected, got {poses.shape}")
    if half_window_m <= 0 or spacing_m <= 0:
        raise JacobianError("window", "half window and spacing must be positive")
    along = poses[:, 0] - poses[0, 0]
    centres = np.arange(0.0, along.max() + 1e-12, spacing_m)
    J = np.zeros((centres.size, images.shape[1], 3))
    for w, c in enumerate(centres):
        near = np.abs(along - c) <= half_window_m
        if near.sum() < 8:
            raise JacobianError("window", f"{near.sum()} frames within {half_window_m:g} m of "
                                          f"{c:.4f} m: too few to fit")
        r = poses[near] - poses[near].mean(axis=0)
        scale = r.std(axis=0)
        if np.any(scale <= 0):
            raise JacobianError("window", f"no motion along every DoF at {c:.4f} m")
        X = np.column_stack([np.ones(near.sum()), r / scale])
        s = np.linalg.svd(X, compute_uv=False)
        if s[-1] / s[0] < 1e-6:
            raise JacobianError("window", f"the motions at {c:.4f} m do not span the 3 DoF")
        coef = np.linalg.lstsq(X, images[near], rcond=None)[0]  # (4, n)
        J[w] = (coef[1:] / scale[:, None]).T
    return PathJacobian(centres, J, source or f"{centres.size} windows of +-{half_window_m:g} "
                                              f"m every {spacing_m:g} m")
