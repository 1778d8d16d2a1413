"""The teach run's programmed motion (paper 001, section IV): what the robot does while the
pressure images that become the demonstration are recorded. No ROS.

The pad starts above the object's starting region; relative to that start, in sim time from
the first frame ``t0``:

1. **descend** by ``descend_m`` at ``approach_speed_m_s`` (into the elastomer: the depth the
   images are taught at),
2. **settle** for ``settle_s``,
3. **traverse** ``length_m`` along +y at ``speed_m_s``: every frame whose stamp falls in this
   phase becomes a step of the demonstration (:meth:`TeachMotion.traverse_window`); with
   ``dither`` (a probe pass along the path, not a demonstration) sine waves of z and roll ride
   on it, so that every window of the path shows the image's change along each DoF
   (:mod:`tactile_servo.core.pad.path_jacobian` fits them),
4. hold.

The motion is a pad velocity (y, z, roll), like the servo's command, so the same IK runs it: at
each frame the velocity that takes the programmed offset from the previous frame's value to
this frame's, ``v(k) = (r(t_k - t0) - r(t_{k-1} - t0)) / (t_k - t_{k-1})``, which the IK's
integration (``r += v (t_k - t_{k-1})``) follows exactly.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tactile_servo.core.config import ConfigError, param

__all__ = ["TeachMotionConfig", "TeachMotion"]


@dataclass
class TeachMotionConfig:
    descend_m: float = param(0.008, "how far the pad goes down from its start (from joint z = "
                             "0, 10 mm above the body: 1 mm into the elastomer on the 3 mm "
                             "beads)", unit="m", low=0.0, high=0.05)
    approach_speed_m_s: float = param(0.01, "speed of the descent", unit="m/s", low=1e-4,
                                      high=0.05)
    settle_s: float = param(0.5, "time at depth before the traverse", unit="s", low=0.0,
                            high=60.0)
    length_m: float = param(0.157, "traverse length along +y (0.157 m at 10 mm/s and 100 Hz: "
                            "1570 steps; the paper's object 1 had 1567)", unit="m", low=1e-4,
                            high=1.0)
    speed_m_s: float = param(0.01, "traverse speed", unit="m/s", low=1e-4, high=0.05)
    dither: list[float] = param([0.0, 0.0, 0.0], "amplitudes of sine waves added to the "
                                "traverse (y, z [m], roll [rad]); 0: none (a demonstration)",
                                low=0.0, high=0.1)
    dither_hz: list[float] = param([1.0, 3.1, 4.7], "the sine waves' frequencies (y, z, roll), "
                                   "different so that the fit tells the DoF apart", unit="Hz",
                                   low=0.01, high=100.0)

    def check(self):
        for name in ("dither", "dither_hz"):
            if len(getattr(self, name)) != 3:
                raise ConfigError(name, getattr(self, name), "3 values (y, z, roll)")


class TeachMotion:
    """The programmed motion; :meth:`velocity` is called once per frame, in stamp order."""

    def __init__(self, config: TeachMotionConfig):
        self.config = config
        self.descend_end_s = config.descend_m / config.approach_speed_m_s
        self.traverse_start_s = self.descend_end_s + config.settle_s
        self.traverse_end_s = self.traverse_start_s + config.length_m / config.speed_m_s
        self.reset()

    def reset(self) -> None:
        self.t0: float | None = None  # the first frame's stamp
        self._last: tuple[float, np.ndarray] | None = None

    def offset(self, tau_s: float) -> np.ndarray:
        """The programmed pose offset (y, z [m], roll [rad]) ``tau_s`` after the start."""
        cfg = self.config
        z = -cfg.approach_speed_m_s * min(max(tau_s, 0.0), self.descend_end_s)
        into = min(max(tau_s - self.traverse_start_s, 0.0),
                   self.traverse_end_s - self.traverse_start_s)
        dither = np.asarray(cfg.dither) * np.sin(2.0 * np.pi * np.asarray(cfg.dither_hz) * into)
        return np.array([cfg.speed_m_s * into, z, 0.0]) + dither

    def velocity(self, t_s: float) -> np.ndarray:
        """The pad velocity (y [m/s], z [m/s], roll [rad/s]) for the frame stamped ``t_s``
        (zero at the first frame, which anchors the motion)."""
        if self.t0 is None:
            self.t0 = t_s
        r = self.offset(t_s - self.t0)
        v = np.zeros(3)
        if self._last is not None and t_s > self._last[0]:
            v = (r - self._last[1]) / (t_s - self._last[0])
        self._last = (t_s, r)
        return v

    def traverse_window(self, t0_s: float) -> tuple[float, float]:
        """(start, end] in sim time of the frames that are steps, for a motion that started at
        the frame stamped ``t0_s``: a frame stamped ``t`` was read after the motion commanded
        up to ``t``."""
        return t0_s + self.traverse_start_s, t0_s + self.traverse_end_s

    def finished(self, t_s: float) -> bool:
        return self.t0 is not None and t_s - self.t0 > self.traverse_end_s
