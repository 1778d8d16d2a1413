"""Piezoresistive skin emulation: contact patches -> foam -> scanned, noisy pressure image.

Pure numpy (no PyBullet, no ROS): the physics backend hands over contact patches in the skin
frame (see :mod:`tactile_servo.core.skin_layout` for the frame), this module turns them into what
the paper's sensor (000, section II-B) would report.

Model, in signal order
----------------------
1. **Contact patch.** A simulator reports a line contact (the bottle across the forearm) as 2-4
   points with an arbitrary, jumping split of the force between them, plus stale points that a
   rolling body has left behind. We keep only what is physical: the total normal force ``F``
   and the segment the touching points span, through the force-weighted centroid. The load is
   spread uniformly along that segment (a single point is a point load).
2. **Foam (2 mm EVA).** The foam spreads a point load into an isotropic Gaussian of std ``sigma``
   on the sensor sheet. A uniform line load from ``a`` to ``b`` then has the closed form, at a
   point with along-segment coordinate ``t`` (from ``a``) and perpendicular distance ``d``,

   .. math:: p = \\frac{F}{\\ell}\\,\\frac{e^{-d^2/2\\sigma^2}}{\\sqrt{2\\pi}\\,\\sigma}
             \\left[\\Phi\\!\\left(\\tfrac{\\ell-t}{\\sigma}\\right)-\\Phi\\!\\left(\\tfrac{-t}{\\sigma}\\right)\\right]

   (``l = |b - a|``; ``Phi`` the normal CDF), and each tactel gets ``p * pitch^2`` newtons. The load
   cannot leave the foam sheet: mirror images at the foam edges keep the total force.
3. **Scan.** Controllers scan their block of rows in parallel, row by row: the row of tactel ``i``
   is sampled at ``t0 + offset_i``; the force at that instant is interpolated linearly between
   the contact states that bracket it (taken ``contact_samples_per_frame`` times per scan), so a
   moving contact is seen skewed.
4. **Read-out.** Per-tactel gain mismatch ``g_i``; a saturating piezoresistive response
   ``s = x^gamma / (1 + x^gamma)`` with ``x = g_i f / f_half``; additive noise (ADC counts):
   white per frame plus a per-tactel AR(1) drift ``z_k+1 = a z_k + sqrt(1 - a^2) d e_k``,
   ``a = exp(-T / tau)``, whose band overlaps the bottle's motion (why the paper's FIR-filtered
   velocity stays unusable, Fig. 4);
   quantisation to ``adc_bits``; dead tactels read 0, stuck ones a constant. The driver inverts the
   nominal response (``g = 1``), so with every effect off the reported force is exact.

The published value per tactel is that force estimate in newtons (cell area ``pitch^2``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy.special import ndtr

from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.skin_layout import SkinCalibration

__all__ = ["ContactPatch", "FoamConfig", "ReadoutConfig", "SkinConfig", "SkinFrame",
           "SkinEmulator", "patch_from_points", "line_load_density"]


@dataclass(frozen=True)
class ContactPatch:
    """A uniform line load (point load when ``a == b``) on the skin surface, skin frame [m, N]."""

    a: np.ndarray  # (2,) segment start (x, y)
    b: np.ndarray  # (2,) segment end
    force_n: float


def patch_from_points(xy: Sequence[Sequence[float]], forces: Sequence[float]) -> ContactPatch | None:
    """One patch from a simulator's touching contact points of one contact pair.

    The total force is the sum. The patch passes through the force-weighted centroid (the points
    that carry force are the ones the solver just refreshed) along the principal direction of
    all touching points, and spans their extent along it. How the force is split between the
    points is discarded on purpose (see module doc). Plain Python: there are only a handful of
    points and this runs at every contact sample.
    """
    total = float(sum(forces))
    k = len(xy)
    if k == 0 or total <= 0.0:
        return None
    cx = sum(p[0] * f for p, f in zip(xy, forces)) / total
    cy = sum(p[1] * f for p, f in zip(xy, forces)) / total
    if k == 1:
        return ContactPatch(np.array([cx, cy]), np.array([cx, cy]), total)
    mx, my = sum(p[0] for p in xy) / k, sum(p[1] for p in xy) / k
    sxx = sum((p[0] - mx) ** 2 for p in xy)
    syy = sum((p[1] - my) ** 2 for p in xy)
    sxy = sum((p[0] - mx) * (p[1] - my) for p in xy)
    angle = 0.5 * math.atan2(2.0 * sxy, sxx - syy)  # principal axis of the 2x2 scatter matrix
    ux, uy = math.cos(angle), math.sin(angle)
    t = [(p[0] - cx) * ux + (p[1] - cy) * uy for p in xy]
    t0, t1 = min(t), max(t)
    return ContactPatch(np.array([cx + t0 * ux, cy + t0 * uy]),
                        np.array([cx + t1 * ux, cy + t1 * uy]), total)


def line_load_density(points: np.ndarray, a: np.ndarray, b: np.ndarray, force: np.ndarray,
                      sigma: float) -> np.ndarray:
    """Pressure [N/m^2] at ``points`` (n, 2) of uniform line loads ``a[k] -> b[k]`` (k, 2) with
    total ``force[k]``, each blurred by an isotropic Gaussian of std ``sigma`` (closed form above).
    A segment shorter than 1 nm is a point load (the 2D Gaussian, the formula's limit).
    """
    a, b = np.atleast_2d(a).tolist(), np.atleast_2d(b).tolist()
    segments = [(*pa, *pb, f) for pa, pb, f in zip(a, b, np.atleast_1d(force).tolist())]
    return _segments_density(points[:, 0], points[:, 1], segments, sigma)


def _segments_density(x: np.ndarray, y: np.ndarray, segments, sigma: float) -> np.ndarray:
    """:func:`line_load_density` for segments given as ``(ax, ay, bx, by, force)`` tuples."""
    norm = 1.0 / (math.sqrt(2.0 * math.pi) * sigma)
    lines, dots = [], []
    for ax, ay, bx, by, f in segments:
        length = math.hypot(bx - ax, by - ay)
        if length < 1e-9:
            dots.append((ax, ay, f * norm * norm))
        else:
            lines.append((ax, ay, (bx - ax) / length, (by - ay) / length, length / sigma,
                          f * norm / length))
    out = np.zeros(len(x))
    k = 0.5 / sigma**2
    if lines:  # (segments, points) arrays, one pass
        ax, ay, ux, uy, length, coef = np.array(lines).T[:, :, None]
        rx, ry = x - ax, y - ay
        t = (rx * ux + ry * uy) * (1.0 / sigma)
        d = rx * uy - ry * ux
        along = ndtr(length - t) - ndtr(-t)
        out += (coef * np.exp(-k * d * d) * along).sum(axis=0)
    if dots:
        ax, ay, coef = np.array(dots).T[:, :, None]
        rx, ry = x - ax, y - ay
        out += (coef * np.exp(-k * (rx * rx + ry * ry))).sum(axis=0)
    return out


# ---------------------------------------------------------------------------------------------
# Configuration


@dataclass
class FoamConfig:
    spread_sigma_m: float = param(
        0.003, "std of the foam's spreading kernel (2 mm EVA plus the object's indentation)",
        unit="m", low=1e-4, high=0.05)
    keep_load_on_sheet: bool = param(
        True, "mirror the load at the foam edges so that no force is lost off the sheet")


@dataclass
class ScanConfig:
    frame_rate_hz: float = param(300.0, "full-frame scan rate of the read-out", unit="Hz",
                                 low=1.0, high=5000.0)
    row_skew: bool = param(True, "sample each row at its own scan time (off: whole frame at once)")
    contact_samples_per_frame: int = param(
        1, "contact states taken per scan period; rows are interpolated linearly between them "
        "(must divide the physics steps per frame)", low=1, high=64, integer=True)


@dataclass
class ReadoutConfig:
    half_scale_force_n: float = param(
        0.5, "tactel force at half of the ADC range (piezoresistive response midpoint)", unit="N",
        low=1e-4, high=100.0)
    response_exponent: float = param(0.85, "exponent gamma of the response s = x^g / (1 + x^g)",
                                     low=0.2, high=3.0)
    adc_bits: int = param(12, "ADC resolution", unit="bit", low=4, high=24, integer=True)
    quantize: bool = param(True, "round readings to whole ADC counts")
    noise_counts: float = param(25.0, "std of the white read-out noise, per tactel and frame",
                                unit="counts", low=0.0, high=1.0e5)
    drift_counts: float = param(
        60.0, "std of the slowly varying per-tactel offset (foam creep, amplifier drift): "
        "in-band noise that a low-pass filter cannot remove", unit="counts", low=0.0, high=1.0e5)
    drift_time_constant_s: float = param(0.05, "correlation time of the drift (AR(1))", unit="s",
                                         low=1e-4, high=100.0)
    gain_mismatch_std: float = param(0.10, "std of the per-tactel relative gain error", low=0.0,
                                     high=0.5)
    # -- effects of a resistive matrix read row by row by several controllers; each
    # is off at 0. Defaults calibrated to the paper's Fig. 4: docs/skin_noise.md (what each
    # number rests on, the calibration)
    row_gain_noise: float = param(
        0.3125, "std of the relative common-mode fluctuation of a row's drive: every tactel of the "
        "row scaled by the same 1 + e", low=0.0, high=0.5)
    row_gain_time_constant_s: float = param(
        0.025, "correlation time of e (AR(1)); 0: new each frame (white)", unit="s", low=0.0,
        high=100.0)
    row_noise_counts: float = param(10.0, "std of the additive noise a row shares (ground "
                                    "bounce of its drive), new each frame", unit="counts",
                                    low=0.0, high=1.0e4)
    column_noise_counts: float = param(10.0, "std of the additive noise a column's amplifier "
                                       "adds to all its cells, new each frame", unit="counts",
                                       low=0.0, high=1.0e4)
    ghosting: float = param(
        0.05, "sneak-path crosstalk of the passive matrix: cell (r, c) gains this times row r's "
        "and column c's loaded counts over the frame's total", low=0.0, high=1.0)
    scan_crosstalk: float = param(
        0.10, "fraction of the previously scanned row's reading (same column, same controller) "
        "left on the column lines when a row is read (incomplete settling)", low=0.0, high=1.0)
    controller_gain_std: float = param(0.03, "std of each read-out controller's static gain "
                                       "error (its reference and amplifiers)", low=0.0,
                                       high=0.5)
    controller_gain_drift: float = param(
        0.02, "std of each controller's slowly varying gain change (AR(1), temperature)",
        low=0.0, high=0.5)
    controller_offset_counts: float = param(
        15.0, "std of each controller's slowly varying offset on all its tactels (AR(1))",
        unit="counts", low=0.0, high=1.0e4)
    controller_drift_time_constant_s: float = param(
        1.0, "correlation time of the controllers' gain and offset drift", unit="s", low=1e-3,
        high=1.0e4)
    creep_fraction: float = param(
        0.375, "share of a tactel's reading that follows the load only slowly (foam creep and "
        "the piezoresistive material's relaxation): reading = (1 - c) f + c z", low=0.0,
        high=1.0)
    creep_rise_time_s: float = param(0.05, "time constant of z towards a rising load", unit="s",
                                     low=1e-4, high=100.0)
    creep_release_time_s: float = param(
        0.3, "time constant of z towards a falling load (slower than the rise: hysteresis)",
        unit="s", low=1e-4, high=100.0)
    dead_from_calibration: bool = param(True, "tactels marked dead in the calibration read 0")
    extra_dead_tactels: list[int] = param([], "further tactel ids that read 0 (fault injection)",
                                          low=0, integer=True)
    stuck_tactels: list[int] = param([], "tactel ids stuck at stuck_counts (fault injection)",
                                     low=0, integer=True)
    stuck_counts: float = param(2048.0, "reading of a stuck tactel", unit="counts", low=0.0)

    @property
    def full_scale(self) -> float:
        return float(2 ** self.adc_bits - 1)


@dataclass
class SkinConfig:
    foam: FoamConfig = field(default_factory=FoamConfig)
    scan: ScanConfig = field(default_factory=ScanConfig)
    readout: ReadoutConfig = field(default_factory=ReadoutConfig)

    def noise_free(self) -> "SkinConfig":
        """The same skin with noise, quantisation, gain mismatch, every read-out effect (matrix,
        controllers, creep) and faults off: the reported force is exact."""
        return SkinConfig(
            foam=FoamConfig(**vars(self.foam)), scan=ScanConfig(**vars(self.scan)),
            readout=ReadoutConfig(**{**vars(self.readout), "quantize": False, "noise_counts": 0.0,
                                     "drift_counts": 0.0, "row_gain_noise": 0.0,
                                     "row_noise_counts": 0.0, "column_noise_counts": 0.0,
                                     "ghosting": 0.0, "scan_crosstalk": 0.0,
                                     "controller_gain_std": 0.0, "controller_gain_drift": 0.0,
                                     "controller_offset_counts": 0.0, "creep_fraction": 0.0,
                                     "gain_mismatch_std": 0.0, "dead_from_calibration": False,
                                     "extra_dead_tactels": [], "stuck_tactels": []}))


# ---------------------------------------------------------------------------------------------
# Emulator


@dataclass(frozen=True)
class SkinFrame:
    """One scanned frame: ``stamp_s`` is the scan start; tactel ``i`` was sampled at
    ``stamp_s + sample_offsets_s[i]``. ``forces_n`` is the read-out estimate per tactel [N]."""

    stamp_s: float
    forces_n: np.ndarray
    sample_offsets_s: np.ndarray


class SkinEmulator:
    """Turns per-physics-step contact patches into scanned frames.

    Call :meth:`contact_forces` at ``samples_per_frame + 1`` evenly spaced instants spanning one
    scan period (true tactel forces then; the last is the next frame's first), then
    :meth:`read_frame` with those states.
    """

    def __init__(self, calibration: SkinCalibration, config: SkinConfig, physics_dt_s: float,
                 foam_bounds_m: Sequence[float], seed: int):
        self.calibration = calibration
        self.config = config
        layout = calibration.layout
        self.n = layout.count
        self.frame_period_s = 1.0 / config.scan.frame_rate_hz
        steps = self.frame_period_s / physics_dt_s
        self.steps_per_frame = int(round(steps))
        if abs(steps - self.steps_per_frame) > 1e-6 or self.steps_per_frame < 1:
            raise ConfigError("scan.frame_rate_hz", config.scan.frame_rate_hz,
                              f"a whole fraction of the physics rate {1 / physics_dt_s:g} Hz")
        self.samples_per_frame = config.scan.contact_samples_per_frame
        if self.steps_per_frame % self.samples_per_frame:
            raise ConfigError("scan.contact_samples_per_frame", self.samples_per_frame,
                              f"a divisor of the {self.steps_per_frame} physics steps per frame")
        self.physics_dt_s = physics_dt_s
        self.cell_area_m2 = layout.pitch_m ** 2
        self.xy = np.ascontiguousarray(calibration.xy)
        self._x, self._y = self.xy[:, 0].copy(), self.xy[:, 1].copy()
        self.foam_bounds_m = tuple(float(v) for v in foam_bounds_m)  # x_lo, x_hi, y_lo, y_hi

        rows, _ = layout.cell_index
        if config.scan.row_skew:
            self.sample_offsets_s = layout.row_sample_offsets(self.frame_period_s)[rows]
        else:
            self.sample_offsets_s = np.zeros(self.n)
        # Row sample time -> the two bracketing contact states and the interpolation weight.
        pos = self.sample_offsets_s / (self.frame_period_s / self.samples_per_frame)
        self._j = np.clip(np.floor(pos).astype(int), 0, self.samples_per_frame - 1)
        self._w = pos - self._j
        self._cols = np.arange(self.n)
        row_counts = layout.mask.sum(axis=1)
        self._row_start = np.concatenate([[0], np.cumsum(row_counts)])
        big = np.finfo(float).max
        self._row_min_x = np.array([self.xy[a:b, 0].min() if b > a else big
                                    for a, b in zip(self._row_start[:-1], self._row_start[1:])])
        self._row_max_x = np.array([self.xy[a:b, 0].max() if b > a else -big
                                    for a, b in zip(self._row_start[:-1], self._row_start[1:])])

        rc = config.readout
        for name, ids in (("extra_dead_tactels", rc.extra_dead_tactels),
                          ("stuck_tactels", rc.stuck_tactels)):
            bad = [i for i in ids if not 0 <= i < self.n]
            if bad:
                raise ConfigError(f"readout.{name}", ids, f"tactel ids in [0, {self.n - 1}]")
        # the burst noise (fault injection) has its own stream: the read-out noise after a
        # burst is the same as without one
        # the matrix effects too (their draws leave the white noise and drift as they were)
        gain_rng, self._noise_rng, self._burst_rng, self._matrix_rng = (
            np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4))
        self.burst_noise_counts = 0.0  # extra white noise while a noise burst is on [counts]
        self.gains = np.clip(1.0 + gain_rng.normal(0.0, rc.gain_mismatch_std, self.n), 0.2, None)
        self.dead = np.zeros(self.n, dtype=bool)
        if rc.dead_from_calibration:
            self.dead |= calibration.dead
        self.dead[list(rc.extra_dead_tactels)] = True
        self.stuck = np.zeros(self.n, dtype=bool)
        self.stuck[list(rc.stuck_tactels)] = True
        self._dead_ids = np.flatnonzero(self.dead & ~self.stuck)
        self._stuck_ids = np.flatnonzero(self.stuck)
        self._gain_over_half = self.gains / rc.half_scale_force_n
        self._noise = np.empty(self.n)
        self._drift_decay = math.exp(-self.frame_period_s / rc.drift_time_constant_s)
        self._drift_innovation = rc.drift_counts * math.sqrt(1.0 - self._drift_decay**2)
        self._drift = rc.drift_counts * self._noise_rng.standard_normal(self.n)  # stationary start
        self._init_matrix_effects(layout, rows)
        # counts_to_force of every whole count: exact, as the formula is elementwise
        self._force_of_count = self.counts_to_force(np.arange(int(rc.full_scale) + 1, dtype=float))

    def _init_matrix_effects(self, layout, rows: np.ndarray) -> None:
        rc, rng = self.config.readout, self._matrix_rng
        self._rows, self._cols_of = rows, layout.cell_index[1]
        self._n_rows, self._n_cols = layout.rows, layout.cols
        blocks = layout.scan_blocks()
        row_block = np.empty(layout.rows, dtype=int)
        for b, block in enumerate(blocks):
            row_block[list(block)] = b
        self._block = row_block[rows]  # each tactel's controller
        # the tactel read just before each one by its controller (same column, previous row of
        # the block), -1 for a block's first row or a cut-out above
        index = -np.ones(layout.mask.shape, dtype=int)
        index[layout.mask] = np.arange(self.n)
        above = np.full(layout.mask.shape, -1)
        above[1:] = index[:-1]
        first_rows = [block.start for block in blocks]
        above[first_rows] = -1
        self._previous = above[layout.mask]
        self._has_previous = np.flatnonzero(self._previous >= 0)
        k = len(blocks)
        self._controller_gain = 1.0 + rc.controller_gain_std * rng.standard_normal(k)
        self._controller_decay = math.exp(-self.frame_period_s
                                          / rc.controller_drift_time_constant_s)
        self._controller_drift = rc.controller_gain_drift * rng.standard_normal(k)
        self._controller_offset = rc.controller_offset_counts * rng.standard_normal(k)
        tau = rc.row_gain_time_constant_s
        self._row_gain_decay = math.exp(-self.frame_period_s / tau) if tau > 0.0 else 0.0
        self._row_gain = rc.row_gain_noise * rng.standard_normal(self._n_rows)  # stationary
        self._creep = np.zeros(self.n)  # z: the slow part of each tactel's reading [N]
        self._creep_rise = 1.0 - math.exp(-self.frame_period_s / rc.creep_rise_time_s)
        self._creep_release = 1.0 - math.exp(-self.frame_period_s / rc.creep_release_time_s)

    # -- step 1-2: contacts -> true tactel forces ------------------------------------------------
    def contact_forces(self, patches: Sequence[ContactPatch]) -> np.ndarray:
        """True force on each tactel [N] for the given patches at one instant."""
        out = np.zeros(self.n)
        if not patches:
            return out
        segments = [(float(p.a[0]), float(p.a[1]), float(p.b[0]), float(p.b[1]), p.force_n)
                    for p in patches]
        if self.config.foam.keep_load_on_sheet:
            segments = self._with_mirror_images(segments)
        # Only rows within reach of a segment are evaluated (the kernel is < 4e-6 of its peak
        # beyond 5 sigma); tactels are row-major, so those rows are one contiguous slice.
        reach = 5.0 * self.config.foam.spread_sigma_m
        lo = min(min(s[0], s[2]) for s in segments) - reach
        hi = max(max(s[0], s[2]) for s in segments) + reach
        rows = np.flatnonzero((self._row_max_x > lo) & (self._row_min_x < hi))
        if rows.size == 0:
            return out
        i0, i1 = self._row_start[rows[0]], self._row_start[rows[-1] + 1]
        out[i0:i1] = _segments_density(self._x[i0:i1], self._y[i0:i1], segments,
                                       self.config.foam.spread_sigma_m)
        out[i0:i1] *= self.cell_area_m2
        return out

    def _with_mirror_images(self, segments):
        """Add each segment's mirror images across the foam edges within 5 sigma of it."""
        x_lo, x_hi, y_lo, y_hi = self.foam_bounds_m
        reach = 5.0 * self.config.foam.spread_sigma_m
        out = list(segments)
        for ax, ay, bx, by, f in segments:
            mirrors_x = [None]
            mirrors_y = [None]
            if min(ax, bx) - x_lo < reach:
                mirrors_x.append(x_lo)
            if x_hi - max(ax, bx) < reach:
                mirrors_x.append(x_hi)
            if min(ay, by) - y_lo < reach:
                mirrors_y.append(y_lo)
            if y_hi - max(ay, by) < reach:
                mirrors_y.append(y_hi)
            for mx in mirrors_x:
                for my in mirrors_y:
                    if mx is None and my is None:
                        continue
                    max_, mbx = (ax, bx) if mx is None else (2 * mx - ax, 2 * mx - bx)
                    may, mby = (ay, by) if my is None else (2 * my - ay, 2 * my - by)
                    out.append((max_, may, mbx, mby, f))
        return out

    # -- step 3-4: scan and read-out --------------------------------------------------------------
    def read_frame(self, stamp_s: float, states: np.ndarray) -> SkinFrame:
        """Scan one frame from true-force ``states`` (samples_per_frame + 1, n) taken at
        ``stamp_s + m * frame_period / samples_per_frame`` (``m = 0 .. samples_per_frame``)."""
        states = np.asarray(states)
        if states.shape != (self.samples_per_frame + 1, self.n):
            raise ValueError(f"states must have shape {(self.samples_per_frame + 1, self.n)}, "
                             f"got {states.shape}")
        if self.samples_per_frame == 1:
            force = states[0] + self._w * (states[1] - states[0])
        else:
            j = self._j
            force = states[j, self._cols] + self._w * (states[j + 1, self._cols]
                                                       - states[j, self._cols])
        return SkinFrame(stamp_s, self.read_out(force), self.sample_offsets_s)

    def read_out(self, force_n: np.ndarray) -> np.ndarray:
        """Piezoresistive response, noise, ADC and the driver's inverse response [N]."""
        rc = self.config.readout
        full = rc.full_scale
        if rc.creep_fraction > 0.0:
            force_n = self._creeping(force_n)
        # the response only where there is force (most of the sheet is unloaded: 0 -> 0 counts)
        xg = np.maximum(force_n * self._gain_over_half, 0.0)
        loaded = np.flatnonzero(xg)
        xg[loaded] **= rc.response_exponent
        counts = full * xg / (1.0 + xg)
        self._matrix_effects(counts)
        if rc.noise_counts > 0.0:
            self._noise_rng.standard_normal(out=self._noise)
            self._noise *= rc.noise_counts
            counts += self._noise
        if rc.drift_counts > 0.0:
            self._noise_rng.standard_normal(out=self._noise)
            self._drift *= self._drift_decay
            self._drift += self._drift_innovation * self._noise
            counts += self._drift
        if self.burst_noise_counts > 0.0:
            counts += self._burst_rng.normal(0.0, self.burst_noise_counts, self.n)
        if rc.quantize:
            np.rint(counts, out=counts)
        np.clip(counts, 0.0, full, out=counts)
        if self._dead_ids.size:
            counts[self._dead_ids] = 0.0
        if self._stuck_ids.size:
            counts[self._stuck_ids] = rc.stuck_counts
        if rc.quantize and float(rc.stuck_counts).is_integer():
            # whole counts 0..full: the inverse response from a table of the same formula
            return self._force_of_count[counts.astype(np.intp)]
        return self.counts_to_force(counts)

    def _creeping(self, force_n: np.ndarray) -> np.ndarray:
        """Creep and hysteresis: ``(1 - c) f + c z`` with ``z`` following ``f`` at the rise
        time constant when the load grows and the (slower) release one when it falls, so that
        a rolling load's reading lags it and leaves a trail."""
        rc = self.config.readout
        z = self._creep
        step = force_n - z
        z += np.where(step > 0.0, self._creep_rise, self._creep_release) * step
        return (1.0 - rc.creep_fraction) * force_n + rc.creep_fraction * z

    def _matrix_effects(self, counts: np.ndarray) -> None:
        """The read-out of a resistive matrix scanned row by row by several controllers, in
        place on the noise-free ``counts``: settling crosstalk from the row read before,
        sneak-path ghosting, each row's common-mode ripple and noise, each column's noise, and
        each controller's gain and offset with their slow drift."""
        rc, rng = self.config.readout, self._matrix_rng
        if rc.scan_crosstalk > 0.0:
            i = self._has_previous
            counts[i] += rc.scan_crosstalk * counts[self._previous[i]]
        if rc.ghosting > 0.0:
            total = float(counts.sum())
            if total > 0.0:
                row_sum = np.bincount(self._rows, counts, self._n_rows)
                col_sum = np.bincount(self._cols_of, counts, self._n_cols)
                counts += rc.ghosting / total * row_sum[self._rows] * col_sum[self._cols_of]
        if rc.row_gain_noise > 0.0:
            a = self._row_gain_decay
            self._row_gain = (a * self._row_gain + math.sqrt(1.0 - a * a) * rc.row_gain_noise
                              * rng.standard_normal(self._n_rows))
            counts *= 1.0 + self._row_gain[self._rows]
        if rc.row_noise_counts > 0.0:
            counts += rc.row_noise_counts * rng.standard_normal(self._n_rows)[self._rows]
        if rc.column_noise_counts > 0.0:
            counts += rc.column_noise_counts * rng.standard_normal(self._n_cols)[self._cols_of]
        drifting = rc.controller_gain_drift > 0.0 or rc.controller_offset_counts > 0.0
        if drifting:
            a = self._controller_decay
            innovation = math.sqrt(1.0 - a * a)
            k = len(self._controller_gain)
            self._controller_drift = (a * self._controller_drift + innovation
                                      * rc.controller_gain_drift * rng.standard_normal(k))
            self._controller_offset = (a * self._controller_offset + innovation
                                       * rc.controller_offset_counts * rng.standard_normal(k))
        if drifting or rc.controller_gain_std > 0.0:
            gain = self._controller_gain + self._controller_drift
            counts *= gain[self._block]
            counts += self._controller_offset[self._block]

    def kill_tactels(self, ids) -> None:
        """These tactels read 0 from the next frame on (a fault: broken traces, not in the
        calibration, so the features must find out for themselves)."""
        self.dead[np.asarray(ids, dtype=int)] = True
        self._dead_ids = np.flatnonzero(self.dead & ~self.stuck)

    def counts_to_force(self, counts: np.ndarray) -> np.ndarray:
        """The driver's inverse of the nominal response (gain 1); saturates just below full scale."""
        rc = self.config.readout
        s = np.clip(counts, 0.0, rc.full_scale - 0.5)
        s /= rc.full_scale - s
        s **= 1.0 / rc.response_exponent
        s *= rc.half_scale_force_n
        return s
