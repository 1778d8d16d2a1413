"""The pad's total contact force, from its own pressure image, and the limit it must never
exceed. No ROS.

A barometric pad measures pressure over its face, so its image integrates to the force it
carries: ``F = sum_i max(p_i, 0) * A`` with ``A`` the area each tactel stands for (its pitch
squared). The estimate misses what lies beyond the pad's edge, so the limit keeps a margin
(``soft_fraction``).

Two rules, one per layer (MoveIt Servo's split: the law respects the limit, a guard it cannot
argue with enforces it):

* :meth:`ContactForceLimit.respect`, the servo's: above ``soft_fraction`` of the limit the z
  velocity is at least ``back_off_gain`` times the excess (+z lifts the pad), so the law backs
  off before the limit is reached;
* :meth:`ContactForceLimit.guard`, the watchdog's: at or above the limit the command is replaced
  by a lift at ``lift_speed_m_s`` with y and roll held (the pad halts along the object), until
  the force is below the limit again.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tactile_servo.core.config import param

__all__ = ["ContactForceConfig", "image_force_n", "ContactForceLimit"]


@dataclass
class ContactForceConfig:
    limit_n: float = param(20.0, "the pad's total contact force never to exceed (its image's "
                           "integral); at it the watchdog halts the pad and lifts it", unit="N",
                           low=0.0, high=1e4, live=True)
    soft_fraction: float = param(0.8, "above this fraction of the limit the servo's z backs "
                                 "off (a margin for the force beyond the pad's edge)", low=0.05,
                                 high=1.0, live=True)
    back_off_gain_m_s_n: float = param(0.002, "z speed away from the object per newton above "
                                       "the soft limit", unit="m/(s N)", low=0.0, high=1.0,
                                       live=True)
    lift_speed_m_s: float = param(0.005, "the watchdog's lift while the force is at or above "
                                  "the limit", unit="m/s", low=0.0, high=1.0, live=True)
    tactel_area_m2: float = param(25e-6, "the area each tactel's pressure stands for (the "
                                  "pitch squared: 5 mm x 5 mm)", unit="m^2", low=1e-8,
                                  high=1e-2)


def image_force_n(image_kpa: np.ndarray, tactel_area_m2: float) -> float:
    """The total normal force [N] a pressure image [kPa] carries: its positive pressures times
    the tactel area (negative read-outs are offsets, not pulls)."""
    p = np.asarray(image_kpa, dtype=float)
    return float(np.clip(p, 0.0, None).sum() * 1e3 * tactel_area_m2)


class ContactForceLimit:
    """The force limit's two rules on a pad velocity ``(y, z, roll)``; counts the watchdog's
    halts."""

    Z = 1  # the velocity's z component: + lifts the pad off the object

    def __init__(self, config: ContactForceConfig):
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.halts = 0  # images at which the watchdog replaced the command
        self.force_n = math.nan  # the last image's

    def measure(self, image_kpa: np.ndarray) -> float:
        self.force_n = image_force_n(image_kpa, self.config.tactel_area_m2)
        return self.force_n

    def respect(self, velocity: np.ndarray, force_n: float) -> np.ndarray:
        """The servo's rule: above the soft limit, z lifts at least in proportion to the
        excess."""
        cfg = self.config
        excess = force_n - cfg.soft_fraction * cfg.limit_n
        v = np.array(velocity, dtype=float)
        if excess > 0 and cfg.back_off_gain_m_s_n > 0:  # 0: no rule, the watchdog alone
            v[self.Z] = max(v[self.Z], cfg.back_off_gain_m_s_n * excess)
        return v

    def exceeded(self, force_n: float) -> bool:
        return force_n >= self.config.limit_n

    def guard(self, velocity: np.ndarray, force_n: float) -> tuple[np.ndarray, bool]:
        """The watchdog's rule: at or above the limit, (the lift, True); else (velocity,
        False)."""
        if not self.exceeded(force_n):
            return np.asarray(velocity, dtype=float), False
        self.halts += 1
        v = np.zeros(3)
        v[self.Z] = self.config.lift_speed_m_s
        return v, True
