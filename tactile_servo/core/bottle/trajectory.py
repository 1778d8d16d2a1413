"""A reference trajectory for the forearm while it balances (paper 000, Fig. 9). No ROS.

The elbow point of the forearm follows ``p(t) = p_0 + A (1 - cos(2 pi (t - t_0) / T)) / 2`` for
``t >= t_0`` (``p_0``: where it starts): it leaves ``p_0`` with zero velocity, reaches ``p_0 + A``
after ``T / 2`` and comes back every period. The forearm stays level (the balancing controller
adds its tilt on top), so the trajectory's accelerations act on the bottle as a disturbance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tactile_servo.core.config import ConfigError, param

__all__ = ["ReferenceTrajectoryConfig", "reference_offset"]


@dataclass
class ReferenceTrajectoryConfig:
    amplitude_m: list[float] = param([0.0, 0.0, 0.0], "A: the elbow point's excursion in "
                                     "base_link (x, y, z); zeros: no trajectory", unit="m",
                                     low=-0.3, high=0.3)
    period_s: float = param(4.0, "T: period of the motion", unit="s", low=0.1, high=1000.0)
    start_s: float = param(2.0, "t_0: when the motion starts (sim time)", unit="s", low=0.0,
                           high=1e6)

    def check(self):
        if len(self.amplitude_m) != 3:
            raise ConfigError("amplitude_m", self.amplitude_m, "3 values (x, y, z)")

    @property
    def active(self) -> bool:
        return any(a != 0.0 for a in self.amplitude_m)


def reference_offset(config: ReferenceTrajectoryConfig, t_s: float) -> np.ndarray:
    """``p(t) - p_0`` [m]."""
    if t_s < config.start_s:
        return np.zeros(3)
    phase = 2.0 * math.pi * (t_s - config.start_s) / config.period_s
    return np.asarray(config.amplitude_m, dtype=float) * 0.5 * (1.0 - math.cos(phase))
