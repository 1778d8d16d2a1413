"""Tactile features from a pressure frame (paper 000, section II-C), no ROS.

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

Over frames (:class:`VelocityEstimator`): the tactile velocity by first difference, eq. (2),
``c_dot = (c(t) - c(t-1)) / (t - t_prev)`` using the stamps above, optionally low-pass filtered
(the paper's 31st-order FIR, or a first-order filter), giving the feature ``y = [c, c_dot]``,
eq. (3).

:func:`normalized_cross_correlation` compares two pressure images (the Jacobian servo's switching
rule, paper 001).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from tactile_servo.core.config import param
from tactile_servo.core.errors import InputError
from tactile_servo.core.skin_layout import SkinCalibration

__all__ = ["FeatureConfig", "VelocityFilterConfig", "ContactFeatures", "ContactExtractor",
           "VelocityEstimator", "TactileFeatures", "FeaturePipeline", "FrameError", "centre_of_pressure", "fir_lowpass",
           "normalized_cross_correlation"]


class FrameError(InputError):
    """A frame cannot be used; ``field`` names the offending field."""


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


@dataclass
class VelocityFilterConfig:
    kind: str = param("raw", "velocity estimate: raw first difference (eq. 2), fir (31st-order "
                      "low-pass of it, paper Fig. 4) or lowpass (first order)",
                      choices=("raw", "fir", "lowpass"))
    fir_order: int = param(31, "FIR filter order (taps = order + 1)", low=1, high=255,
                           integer=True)
    fir_cutoff_hz: float = param(10.0, "FIR cut-off frequency", unit="Hz", low=0.1, high=1000.0)
    lowpass_time_constant_s: float = param(0.03, "first-order filter time constant", unit="s",
                                           low=1e-4, high=10.0)
    nominal_rate_hz: float = param(300.0, "frame rate the filters are designed for", unit="Hz",
                                   low=1.0, high=10000.0)


@dataclass(frozen=True)
class ContactFeatures:
    """One frame's features. ``stamp_s`` is the effective sample time (see module doc)."""

    stamp_s: float
    in_contact: bool
    position_m: float  # c, along the skin's x
    lateral_m: float  # centre of pressure across (skin y)
    force_n: float
    area_m2: float
    region_tactels: int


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

    def extract(self, stamp_s: float, image: np.ndarray) -> ContactFeatures:
        """Features of one frame (rows x cols, N per tactel). Raises FrameError on bad input."""
        image = np.asarray(image)
        if image.shape != self.shape:
            raise FrameError("image", f"has shape {image.shape}, expected {self.shape}")
        bad = ~np.isfinite(image) & self.mask
        if bad.any():
            r, k = np.argwhere(bad)[0]
            raise FrameError("data", f"{int(bad.sum())} non-finite tactels (first at row {r}, "
                                     f"col {k})")
        active = (image > self.config.threshold_n) & self.usable
        none = ContactFeatures(stamp_s, False, math.nan, math.nan, 0.0, 0.0, 0)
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
        return ContactFeatures(t, contact, c, lateral, total, n * self.cell_area_m2, n)


def fir_lowpass(order: int, cutoff_hz: float, rate_hz: float) -> np.ndarray:
    """Linear-phase low-pass FIR taps (Hamming-windowed sinc), unit DC gain; delay order/2."""
    n = np.arange(order + 1) - order / 2
    fc = cutoff_hz / rate_hz
    taps = 2 * fc * np.sinc(2 * fc * n) * np.hamming(order + 1)
    return taps / taps.sum()


class VelocityEstimator:
    """Tactile velocity from successive contact positions, eq. (2), with an optional filter.

    The first difference uses the actual stamps; the filters run on that raw sequence (the FIR
    starts with zeros in its window: a new contact starts from rest, so one noisy first
    difference is not taken as 32 samples of motion). Losing the contact resets the estimator
    (a difference across a gap means nothing).
    """

    def __init__(self, config: VelocityFilterConfig):
        self.config = config
        self.taps = fir_lowpass(config.fir_order, config.fir_cutoff_hz, config.nominal_rate_hz)
        self.reset()

    def reset(self) -> None:
        self._last: tuple[float, float] | None = None
        self._raw: deque[float] = deque(maxlen=len(self.taps))
        self._lowpass: float | None = None

    def update(self, stamp_s: float, position_m: float) -> float:
        """The velocity estimate after this sample [m/s] (0 until two samples are known)."""
        if self._last is None:
            self._last = (stamp_s, position_m)
            return 0.0
        t0, c0 = self._last
        dt = stamp_s - t0
        self._last = (stamp_s, position_m)
        if not dt > 0.0:
            raise FrameError("header.stamp", f"does not increase ({stamp_s} after {t0})")
        raw = (position_m - c0) / dt
        kind = self.config.kind
        if kind == "raw":
            return raw
        if kind == "lowpass":
            a = 1.0 - math.exp(-dt / self.config.lowpass_time_constant_s)
            self._lowpass = raw if self._lowpass is None else self._lowpass + a * (raw - self._lowpass)
            return self._lowpass
        if not self._raw:  # a new contact starts from rest: zeros before its first difference
            self._raw.extend([0.0] * (len(self.taps) - 1))
        self._raw.append(raw)
        return float(self.taps @ np.asarray(self._raw)[::-1])


@dataclass(frozen=True)
class TactileFeatures:
    """What the features node publishes for one frame: y = [c, c_dot] (eq. 3) and the contact.

    Without contact ``position_m`` holds the last contact's value (0 before any) and
    ``velocity_m_s`` is 0; ``lateral_m`` is 0.
    """

    stamp_s: float
    in_contact: bool
    position_m: float
    lateral_m: float
    velocity_m_s: float
    force_n: float
    area_m2: float
    region_tactels: int


class FeaturePipeline:
    """Frame -> :class:`TactileFeatures`: extraction, eq. (1), then the velocity, eq. (2), with
    the velocity reset on a lost contact. The features node and the in-process loop both run it.
    """

    def __init__(self, extractor: ContactExtractor, velocity: VelocityFilterConfig):
        self.extractor = extractor
        self.velocity = VelocityEstimator(velocity)
        self.reset()

    def reset(self) -> None:
        self.velocity.reset()
        self._held_position = 0.0

    def update(self, stamp_s: float, image: np.ndarray) -> TactileFeatures:
        """Features of one frame (rows x cols, N per tactel); FrameError on a bad frame (nothing
        is published for it)."""
        f = self.extractor.extract(stamp_s, image)
        if f.in_contact:
            c_dot = self.velocity.update(f.stamp_s, f.position_m)
            self._held_position = f.position_m
            return TactileFeatures(f.stamp_s, True, f.position_m, f.lateral_m, c_dot, f.force_n,
                                   f.area_m2, f.region_tactels)
        self.velocity.reset()
        return TactileFeatures(f.stamp_s, False, self._held_position, 0.0, 0.0, f.force_n,
                               f.area_m2, f.region_tactels)


def normalized_cross_correlation(a: np.ndarray, b: np.ndarray,
                                 mask: np.ndarray | None = None) -> float:
    """Zero-mean normalised cross-correlation of two pressure images over ``mask`` (all cells
    by default): 1 for images equal up to gain and offset, 0 for unrelated ones. 0 if either
    image is constant."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise FrameError("image", f"shapes differ: {a.shape} and {b.shape}")
    if mask is not None:
        a, b = a[mask], b[mask]
    a, b = a - a.mean(), b - b.mean()
    denom = math.sqrt(float(a.ravel() @ a.ravel()) * float(b.ravel() @ b.ravel()))
    return float(a.ravel() @ b.ravel()) / denom if denom > 0.0 else 0.0
