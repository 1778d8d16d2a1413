"""Tactile features from a pressure frame (paper 000, section II-C), eq. (1); no ROS.

Per frame (:class:`ContactExtractor`):

1. Tactels below ``threshold_n`` and tactels marked dead in the calibration are set aside.
2. The remaining tactels are grouped into connected regions on the sensor matrix (4- or
   8-neighbourhood); the contact region ``R`` is the region carrying the most force (noise
   blobs of a few tactels carry little, so this is robust where "most tactels" is not).
3. Centre of pressure, eq. (1): ``c = sum_R f_ij c_ij / sum_R f_ij`` with ``c_ij`` the calibrated
   tactel positions, so the result has sub-tactel resolution and is in metres in the skin frame.
   Also the total normal force, the contact area (tactels in ``R`` times the cell area) and a
   contact flag (force and size above their minimums).
4. Scan timing: each row is sampled at its own time; the feature is stamped at the force-weighted
   mean sample time of the region's tactels, ``t = t_frame + sum_R f_ij dt_ij / sum_R f_ij``,
   which is when the measured ``c`` was true for a contact moving at constant speed.

The velocity over frames, eq. (2), is :mod:`tactile_servo.core.bottle.velocity`; the two
together, eq. (3), :mod:`tactile_servo.core.bottle.feature_pipeline`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from tactile_servo.core.config import param
from tactile_servo.core.errors import FrameError
from tactile_servo.core.skin_layout import SkinCalibration

__all__ = ["FrameError", "TactileFeatures", "FeatureConfig", "ContactExtractor",
           "centre_of_pressure"]


def centre_of_pressure(forces_n: np.ndarray, positions_m: np.ndarray,
                       threshold_n: float = 0.0) -> tuple[np.ndarray, float]:
    """Force-weighted centre of pressure, eq. (1), over the tactels above ``threshold_n``
    (no region selection). Returns ``(c, total force)``; ``c`` is NaN without any such tactel."""
    forces_n = np.asarray(forces_n, dtype=float)
    weights = np.where(forces_n > threshold_n, forces_n, 0.0)
    total = float(weights.sum())
    if total <= 0.0:
        return np.full(positions_m.shape[1], np.nan), 0.0
    return weights @ positions_m / total, total


@dataclass(frozen=True)
class TactileFeatures:
    """One frame's tactile features: y = [c, c_dot] (eq. 3) and the contact they come from.

    The one record from the extractor to the servo: :class:`ContactExtractor` fills eq. (1)
    (velocity 0), :class:`~tactile_servo.core.bottle.feature_pipeline.FeaturePipeline` adds the
    velocity, eq. (2), the ``tactile/features`` codec carries it, and the controllers' gate
    admits it. ``stamp_s`` is the effective sample time (see the module doc). Without contact
    the pipeline's record holds the last contact's ``position_m`` (0 before any) and
    ``velocity_m_s`` and ``lateral_m`` are 0 (two-dimensional output: ``lateral_m`` is held
    too). ``lateral_velocity_m_s`` is eq. (2) across the skin, in the two-dimensional output
    only (0 otherwise).
    """

    stamp_s: float
    in_contact: bool
    position_m: float  # c, along the skin's x
    lateral_m: float  # centre of pressure across (skin y)
    velocity_m_s: float  # c_dot
    force_n: float = 0.0
    area_m2: float = 0.0
    region_tactels: int = 0
    stray_tactels: int = 0  # above threshold, usable, outside the contact region
    lateral_velocity_m_s: float = 0.0  # d(lateral)/dt (two-dimensional output)


@dataclass
class FeatureConfig:
    threshold_n: float = param(0.02, "tactel force below which a tactel is not in contact",
                               unit="N", low=0.0, high=100.0)
    connectivity: int = param(4, "neighbourhood of connected regions on the matrix",
                              choices=(4, 8), integer=True)
    min_region_tactels: int = param(3, "fewest tactels of a contact region", low=1,
                                    high=100000, integer=True)
    min_force_n: float = param(0.3, "least total force of a contact", unit="N", low=0.0,
                               high=1000.0)
    max_stray_tactels: int = param(10, "a frame with more tactels above threshold outside the "
                                   "contact region than this is counted noisy (health only)",
                                   low=0, high=100000, integer=True)
    dead_detect_checks: int = param(
        3, "a tactel reading 0 between two loaded neighbours (above and below, or left and "
        "right, above dead_detect_neighbour_n) at this many checks in a row is declared dead and "
        "read from its neighbours (0 = no detection)", low=0, high=100000, integer=True)
    dead_detect_every: int = param(6, "check every k-th frame (6: 50 Hz at 300 Hz)", low=1,
                                   high=100000, integer=True)
    inpaint_found_dead: bool = param(True, "read a tactel found dead as the mean of its live "
                                     "4-neighbours (off: just leave it out, as the calibrated "
                                     "dead ones are)")
    dead_detect_neighbour_n: float = param(0.03, "neighbour force for that rule (7 noise std)",
                                           unit="N", low=0.0, high=100.0)


class ContactExtractor:
    """Eq. (1) on the contact region of a frame, for one skin calibration."""

    def __init__(self, calibration: SkinCalibration, config: FeatureConfig,
                 sample_offsets_s: np.ndarray):
        self.calibration = calibration
        self.config = config
        layout = calibration.layout
        self.shape = (layout.rows, layout.cols)
        self.mask = layout.mask
        self.usable = layout.to_image((~calibration.dead).astype(np.float32)) > 0.5
        self.x_img = layout.to_image(calibration.xy[:, 0])
        self.y_img = layout.to_image(calibration.xy[:, 1])
        self.offsets_img = layout.to_image(np.asarray(sample_offsets_s, dtype=float))
        self.cell_area_m2 = layout.pitch_m ** 2
        self.structure = ndimage.generate_binary_structure(2, 1 if config.connectivity == 4 else 2)
        self._inpaint: list[tuple[int, int]] = []  # cells found dead at run time
        self._inpaint_neighbours: list[tuple] = []
        # cells whose value takes part: the live ones and those read from their neighbours
        self._counted = self.usable

    def extract(self, stamp_s: float, image: np.ndarray) -> TactileFeatures:
        """Eq. (1) on one frame (rows x cols, N per tactel); ``velocity_m_s`` is left 0 (eq. 2
        needs the frames before). Raises FrameError on bad input."""
        image = np.asarray(image)
        if image.shape != self.shape:
            raise FrameError("image", f"has shape {image.shape}, expected {self.shape}")
        bad = ~np.isfinite(image) & self.mask
        if bad.any():
            r, k = np.argwhere(bad)[0]
            raise FrameError("data", f"{int(bad.sum())} non-finite tactels (first at row {r}, "
                                     f"col {k})")
        if self._inpaint_neighbours:
            image = self._inpainted(image)
        active = (image > self.config.threshold_n) & self._counted
        none = TactileFeatures(stamp_s, False, math.nan, math.nan, 0.0)
        loaded = np.flatnonzero(active.any(axis=1))
        if loaded.size == 0:
            return none
        # only the rows between the first and the last loaded one: the same regions, in the same
        # (raster) order, as on the whole matrix, for a fraction of the work
        rows = slice(int(loaded[0]), int(loaded[-1]) + 1)
        labels, count = ndimage.label(active[rows], structure=self.structure)
        window = image[rows]
        region_force = np.bincount(labels.ravel(), weights=window.ravel(),
                                   minlength=count + 1)[1:]  # what ndimage.sum_labels computes
        best = int(np.argmax(region_force)) + 1
        region = labels == best
        f = window[region].astype(float)
        total = float(f.sum())
        n = int(region.sum())
        c = float(f @ self.x_img[rows][region]) / total
        lateral = float(f @ self.y_img[rows][region]) / total
        t = stamp_s + float(f @ self.offsets_img[rows][region]) / total
        contact = n >= self.config.min_region_tactels and total >= self.config.min_force_n
        stray = int(np.count_nonzero(labels)) - n
        return TactileFeatures(t, contact, c, lateral, 0.0, total, n * self.cell_area_m2, n,
                               stray)

    def set_aside(self, cells: np.ndarray) -> None:
        """Treat these (row, col) cells as dead from now on (found dead at run time) and read
        them as the mean of their usable 4-neighbours: a hole in the contact would otherwise
        pull the centre of pressure towards one side as the load rolls over it."""
        self.usable[cells[:, 0], cells[:, 1]] = False
        if not self.config.inpaint_found_dead:
            return  # _counted is self.usable
        self._inpaint.extend((int(r), int(c)) for r, c in cells)
        self._inpaint_neighbours = []
        rows, cols = self.shape
        for r, c in self._inpaint:
            near = [(r + dr, c + dc) for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))
                    if 0 <= r + dr < rows and 0 <= c + dc < cols]
            near = [(a, b) for a, b in near if self.usable[a, b]]
            self._inpaint_neighbours.append((r, c, tuple(a for a, _ in near),
                                             tuple(b for _, b in near)))
        self._counted = self.usable.copy()
        self._counted[tuple(np.array(self._inpaint).T)] = True

    def _inpainted(self, image: np.ndarray) -> np.ndarray:
        image = np.array(image, dtype=float)
        for r, c, nr, nc in self._inpaint_neighbours:
            image[r, c] = image[nr, nc].mean() if nr else 0.0
        return image
