"""The 40-tactel barometric pad of paper 001 (the Takkarray of Fig. 5), numpy only.

Geometry (``PadLayoutConfig``; ``config/pad_sim.yaml`` carries these numbers under
``sim.pad``): a rectangle of ``rows`` x ``cols`` MEMS barometers at ``pitch_m``, rows across the object (x), columns along it
(y), centred on the pad's face, under an elastomer layer. The defaults, 5 x 8 at 5 mm, make a
25 x 40 mm pad like the paper's Takkarray (40 elements in a rectangle; the paper gives no pitch).

Per frame (:meth:`PadSensor.read`), two stages of the elastomer, then the read-out:

1. **The contact patch.** A bump of curvature radius ``R`` pressed ``d`` into the elastomer
   touches it over a patch, not at a point: the layer is thin on a rigid board (the barometers),
   so it acts as a bed of springs (a Winkler foundation) and its local pressure is proportional
   to the local indentation, ``d - u^2 / (2 R)``, over the patch ``|u| <= sqrt(2 R d)``. A bead
   (sphere) makes a disc, a disc lying across the object (cylinder, axis along x) a strip across
   the pad; flat faces (the ridges, the bar) keep PyBullet's own contact points, whose manifold
   already spans the face. Each contact's normal force (PyBullet's) is shared over its patch in
   proportion to the indentation: a bigger bead at the same indentation spreads the same force
   wider, a deeper press widens the patch (``PadContacts`` carries the indentation and the radii,
   :meth:`sim_bridge.pad.world.PadWorld.contacts`). ``contact_patch: false`` keeps the point
   model (every contact a point) for comparison.
2. **Spreading.** Every patch element's force spreads through the layer onto the board as a
   Gaussian of ``spread_sigma_m`` (a rubber layer of a few millimetres spreads a point load over
   a few millimetres): the pressure at a barometer is ``sum_j f_j exp(-d_ij^2 / 2 s^2) / (2 pi
   s^2)`` [Pa].
3. **The read-out** of MEMS barometers: a per-tactel offset (the ambient and the cast-in stress of
   the elastomer, removed by a tare at start-up with what remains), a slow drift (AR(1)), white
   noise and quantisation to the sensor's resolution, in kPa.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from tactile_servo.core.config import param

__all__ = ["PadContacts", "PadLayoutConfig", "PadReadoutConfig", "PadConfig", "PadSensor"]


class PadContacts(NamedTuple):
    """The pad's contacts with the object in one frame, in the pad's face frame."""

    xy_m: np.ndarray  # (k, 2) positions (x across, y along)
    forces_n: np.ndarray  # (k,) normal forces, >= 0
    depth_m: np.ndarray  # (k,) indentation of the elastomer, >= 0
    radii_m: np.ndarray  # (k, 2) the bump's curvature radius along x and y (inf: flat)

    @classmethod
    def points(cls, xy_m, forces_n) -> "PadContacts":
        """Point contacts (no patch): the contacts at ``xy_m`` with ``forces_n``."""
        xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
        return cls(xy, np.asarray(forces_n, dtype=float).ravel(), np.zeros(len(xy)),
                   np.full((len(xy), 2), math.inf))

    @classmethod
    def none(cls) -> "PadContacts":
        return cls.points(np.zeros((0, 2)), np.zeros(0))


@dataclass
class PadLayoutConfig:
    rows: int = param(5, "barometers across the object (x)", low=1, high=64, integer=True)
    cols: int = param(8, "barometers along the object (y)", low=1, high=64, integer=True)
    pitch_m: float = param(0.005, "centre-to-centre spacing", unit="m", low=0.001, high=0.05)
    spread_sigma_m: float = param(0.003, "std of the elastomer's spreading of a point load",
                                  unit="m", low=1e-4, high=0.05)
    contact_patch: bool = param(True, "share each contact's force over the patch its bump makes "
                                "in the elastomer (radius and indentation); false: every contact "
                                "a point")
    patch_samples: int = param(9, "patch elements per axis of a curved contact (odd)", low=1,
                               high=101, integer=True)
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

    def patch_elements(self, contacts: PadContacts) -> tuple[np.ndarray, np.ndarray]:
        """Each contact's patch as elements: (e, 2) positions [m] and (e,) forces [N]. The
        force is shared in proportion to the local indentation ``d - u^2 / (2 R)`` (a
        Winkler layer) over ``|u| <= sqrt(2 R d)`` along each curved axis."""
        lay = self.config.layout
        xy, forces = np.asarray(contacts.xy_m, float), np.asarray(contacts.forces_n, float)
        if not lay.contact_patch or len(xy) == 0:
            return xy.reshape(-1, 2), forces
        unit = np.linspace(-1.0, 1.0, lay.patch_samples)
        points, loads = [], []
        for c, f, d, radii in zip(xy, forces, contacts.depth_m, contacts.radii_m):
            curved = np.isfinite(radii) & (d > 0)
            half = np.where(curved, np.sqrt(2.0 * np.where(curved, radii, 0.0) * d), 0.0)
            ux, uy = np.meshgrid(unit * half[0] if curved[0] else np.zeros(1),
                                 unit * half[1] if curved[1] else np.zeros(1), indexing="ij")
            depth = d - sum(u**2 / (2.0 * r) for u, r, on in zip((ux, uy), radii, curved) if on)
            w = np.clip(depth, 0.0, None).ravel() if curved.any() else np.ones(1)
            if w.sum() <= 0.0:  # a patch of zero extent: the point itself
                ux, uy, w = np.zeros(1), np.zeros(1), np.ones(1)
            points.append(np.column_stack([c[0] + ux.ravel(), c[1] + uy.ravel()]))
            loads.append(f * w / w.sum())
        return np.concatenate(points), np.concatenate(loads)

    def pressure_kpa(self, contacts: PadContacts) -> np.ndarray:
        """The true pressure at each barometer [kPa] for ``contacts``."""
        s = self.config.layout.spread_sigma_m
        xy, forces = self.patch_elements(contacts)
        if len(xy) == 0:
            return np.zeros(self.shape)
        d2 = ((self.x.ravel()[:, None] - xy[None, :, 0]) ** 2
              + (self.y.ravel()[:, None] - xy[None, :, 1]) ** 2)
        out = np.exp(-0.5 * d2 / s**2) @ forces
        return out.reshape(self.shape) / (2 * math.pi * s**2) * 1e-3

    def read(self, contacts: PadContacts) -> np.ndarray:
        """One frame as the barometers report it [kPa], float32."""
        ro = self.config.readout
        p = self.pressure_kpa(contacts) + self.offsets
        if ro.drift_std_kpa > 0:
            self._drift = (self._decay * self._drift + ro.drift_std_kpa
                           * math.sqrt(1 - self._decay**2) * self._rng.standard_normal(self.shape))
            p += self._drift
        if ro.noise_kpa > 0:
            p += ro.noise_kpa * self._rng.standard_normal(self.shape)
        if ro.resolution_kpa > 0:
            p = np.round(p / ro.resolution_kpa) * ro.resolution_kpa
        return p.astype(np.float32)
