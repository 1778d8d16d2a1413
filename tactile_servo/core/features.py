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
           "DeadTactelMonitor", "VelocityEstimator", "TactileFeatures", "FeatureHealth",
           "FeaturePipeline", "FrameError", "centre_of_pressure", "fir_lowpass",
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
    dead_detect_neighbour_n: float = param(0.03, "neighbour force for that rule (7 noise std)", unit="N",
                                           low=0.0, high=100.0)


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
    stray_tactels: int = 0  # above threshold, usable, outside the contact region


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
        if self._inpaint_neighbours:
            image = self._inpainted(image)
        active = (image > self.config.threshold_n) & self._counted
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
        stray = int(np.count_nonzero(labels)) - n
        return ContactFeatures(t, contact, c, lateral, total, n * self.cell_area_m2, n, stray)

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


class DeadTactelMonitor:
    """Finds tactels that died during a run (read 0 under load) from the frames alone.

    A live tactel between two loaded neighbours is loaded too (the foam spreads a load over more
    than a pitch, and a contact's profile has one peak), so one that reads 0 while both
    neighbours above and below, or both left and right, read above ``dead_detect_neighbour_n``
    at ``dead_detect_checks`` checks in a row is declared dead (a whole dead row segment under
    a contact line is found by its loaded rows on either side).
    """

    def __init__(self, extractor: ContactExtractor, config: FeatureConfig):
        self.extractor = extractor
        self.config = config
        self._run = np.zeros(extractor.shape, dtype=np.int32)
        self._pad = np.zeros((extractor.shape[0] + 2, extractor.shape[1] + 2), dtype=np.int8)
        self._frames = 0
        self.found: list[tuple[int, int]] = []

    def observe(self, image: np.ndarray) -> np.ndarray:
        """Look at one frame; the (row, col) cells newly declared dead (also set aside). Only
        every ``dead_detect_every``-th frame is checked (the check costs a third of an
        extraction; a tactel dies once)."""
        self._frames += 1
        if (self._frames - 1) % self.config.dead_detect_every:
            return np.zeros((0, 2), dtype=np.intp)
        ex = self.extractor
        loaded = self._pad
        loaded[1:-1, 1:-1] = (image > self.config.dead_detect_neighbour_n) & ex.usable
        between = ((loaded[:-2, 1:-1] & loaded[2:, 1:-1])  # loaded above and below
                   | (loaded[1:-1, :-2] & loaded[1:-1, 2:]))  # or left and right
        suspect = (image <= 0.0) & between.astype(bool) & ex.usable
        self._run = np.where(suspect, self._run + 1, 0)
        cells = np.argwhere(self._run >= self.config.dead_detect_checks)
        if cells.size:
            ex.set_aside(cells)
            self._run[cells[:, 0], cells[:, 1]] = 0
            self.found.extend((int(r), int(c)) for r, c in cells)
        return cells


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


@dataclass
class FeatureHealth:
    """What the features saw so far (the node's /diagnostics values and state)."""

    frames: int = 0
    contact_frames: int = 0
    noisy_frames: int = 0  # more stray tactels than max_stray_tactels
    dead_tactels_found: int = 0  # by the DeadTactelMonitor
    last_noisy: bool = False
    last_contact: bool = False

    def frame(self, f: ContactFeatures, max_stray: int) -> None:
        self.frames += 1
        self.contact_frames += f.in_contact
        self.last_noisy = f.stray_tactels > max_stray
        self.noisy_frames += self.last_noisy
        self.last_contact = f.in_contact

    def as_dict(self) -> dict[str, int]:
        return {"frames": self.frames, "contact_frames": self.contact_frames,
                "noisy_frames": self.noisy_frames, "dead_tactels_found": self.dead_tactels_found}

    def state(self) -> tuple[bool, str]:
        """(degraded, message) after the last frame."""
        if self.last_noisy:
            return True, "noisy frame: many tactels loaded outside the contact"
        if self.dead_tactels_found:
            return True, f"{self.dead_tactels_found} tactels found dead at run time"
        return (False, "contact") if self.last_contact else (False, "no contact")


class FeaturePipeline:
    """Frame -> :class:`TactileFeatures`: extraction, eq. (1), then the velocity, eq. (2), with
    the velocity reset on a lost contact. The features node and the in-process loop both run it.
    """

    def __init__(self, extractor: ContactExtractor, velocity: VelocityFilterConfig):
        self.extractor = extractor
        self.velocity = VelocityEstimator(velocity)
        self.dead_monitor = (DeadTactelMonitor(extractor, extractor.config)
                             if extractor.config.dead_detect_checks > 0 else None)
        self.health = FeatureHealth()
        self.reset()

    def reset(self) -> None:
        self.velocity.reset()
        self._held_position = 0.0

    def update(self, stamp_s: float, image: np.ndarray) -> TactileFeatures:
        """Features of one frame (rows x cols, N per tactel); FrameError on a bad frame (nothing
        is published for it)."""
        f = self.extractor.extract(stamp_s, image)
        if self.dead_monitor is not None:
            self.health.dead_tactels_found += len(self.dead_monitor.observe(np.asarray(image)))
        self.health.frame(f, self.extractor.config.max_stray_tactels)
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
