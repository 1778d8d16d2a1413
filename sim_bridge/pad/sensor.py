"""The 40-tactel barometric pad of paper 001 (the Takkarray of Fig. 5), numpy only.

Geometry (``PadLayoutConfig``; ``config/pad_sim.yaml`` carries these numbers under
``sim.pad``): a rectangle of ``rows`` x ``cols`` MEMS barometers at ``pitch_m``, rows across the object (x), columns along it
(y), centred on the pad's face, under an elastomer layer. The defaults, 5 x 8 at 5 mm, make a
25 x 40 mm pad like the paper's Takkarray (40 elements in a rectangle; the paper gives no pitch).

Per frame (:meth:`PadSensor.read`): each contact point's normal force spreads through the
elastomer as a Gaussian of ``spread_sigma_m`` (a 5 mm rubber layer spreads a point load over a
few millimetres), so the pressure at a barometer is ``sum_j f_j exp(-d_ij^2 / 2 s^2) / (2 pi
s^2)`` [Pa]; then the read-out of MEMS barometers: a per-tactel offset (the ambient and the
cast-in stress of the elastomer, removed by a tare at start-up with what remains), a slow drift
(AR(1)), white noise and quantisation to the sensor's resolution, in kPa.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tactile_servo.core.config import param

__all__ = ["PadLayoutConfig", "PadReadoutConfig", "PadConfig", "PadSensor"]


@dataclass
class PadLayoutConfig:
    rows: int = param(5, "barometers across the object (x)", low=1, high=64, integer=True)
    cols: int = param(8, "barometers along the object (y)", low=1, high=64, integer=True)
    pitch_m: float = param(0.005, "centre-to-centre spacing", unit="m", low=0.001, high=0.05)
    spread_sigma_m: float = param(0.003, "std of the elastomer's spreading of a point load",
                                  unit="m", low=1e-4, high=0.05)
    frame_rate_hz: float = param(100.0, "frames per second of the whole array (the barometers "
                                 "are read in turn by one bus)", unit="Hz", low=1.0, high=1000.0)


@dataclass
class PadReadoutConfig:
    offset_std_kpa: float = param(0.2, "per-barometer offset left after the start-up tare",
                                  unit="kPa", low=0.0, high=100.0)
    drift_std_kpa: float = param(0.05, "std of the slow per-barometer drift", unit="kPa",
                                 low=0.0, high=100.0)
    drift_time_constant_s: float = param(5.0, "correlation time of the drift (AR(1))",
                                         unit="s", low=0.01, high=1e5)
    noise_kpa: float = param(0.02, "white read-out noise per barometer and frame", unit="kPa",
                             low=0.0, high=100.0)
    resolution_kpa: float = param(0.01, "quantisation step (0 = none)", unit="kPa", low=0.0,
                                  high=10.0)


@dataclass
class PadConfig:
    layout: PadLayoutConfig = field(default_factory=PadLayoutConfig)
    readout: PadReadoutConfig = field(default_factory=PadReadoutConfig)

    def noise_free(self) -> "PadConfig":
        return PadConfig(PadLayoutConfig(**vars(self.layout)),
                         PadReadoutConfig(0.0, 0.0, self.readout.drift_time_constant_s, 0.0, 0.0))


class PadSensor:
    """Contact points in the pad's face frame -> one pressure frame (rows x cols, kPa)."""

    def __init__(self, config: PadConfig, seed: int):
        self.config = config
        lay = config.layout
        x = (np.arange(lay.rows) - (lay.rows - 1) / 2) * lay.pitch_m
        y = (np.arange(lay.cols) - (lay.cols - 1) / 2) * lay.pitch_m
        self.x, self.y = np.meshgrid(x, y, indexing="ij")  # (rows, cols)
        self.shape = (lay.rows, lay.cols)
        offset_rng, self._rng = (np.random.default_rng(s)
                                 for s in np.random.SeedSequence(seed).spawn(2))
        ro = config.readout
        self.offsets = ro.offset_std_kpa * offset_rng.standard_normal(self.shape)
        self._decay = math.exp(-1.0 / (lay.frame_rate_hz * ro.drift_time_constant_s))
        self._drift = ro.drift_std_kpa * self._rng.standard_normal(self.shape)

    @property
    def positions_m(self) -> np.ndarray:
        """(rows * cols, 2) tactel centres (x, y) in the face frame, row-major."""
        return np.column_stack([self.x.ravel(), self.y.ravel()])

    def pressure_kpa(self, xy: np.ndarray, forces_n: np.ndarray) -> np.ndarray:
        """The true pressure at each barometer [kPa] for contacts at ``xy`` (k, 2) [m]."""
        s = self.config.layout.spread_sigma_m
        out = np.zeros(self.shape)
        for (px, py), f in zip(np.asarray(xy), np.asarray(forces_n)):
            d2 = (self.x - px) ** 2 + (self.y - py) ** 2
            out += f * np.exp(-0.5 * d2 / s**2)
        return out / (2 * math.pi * s**2) * 1e-3

    def read(self, xy: np.ndarray, forces_n: np.ndarray) -> np.ndarray:
        """One frame as the barometers report it [kPa], float32."""
        ro = self.config.readout
        p = self.pressure_kpa(xy, forces_n) + self.offsets
        if ro.drift_std_kpa > 0:
            self._drift = (self._decay * self._drift + ro.drift_std_kpa
                           * math.sqrt(1 - self._decay**2) * self._rng.standard_normal(self.shape))
            p += self._drift
        if ro.noise_kpa > 0:
            p += ro.noise_kpa * self._rng.standard_normal(self.shape)
        if ro.resolution_kpa > 0:
            p = np.round(p / ro.resolution_kpa) * ro.resolution_kpa
        return p.astype(np.float32)
