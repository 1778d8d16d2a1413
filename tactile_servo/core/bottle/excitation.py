"""Excitation added to a controller's command for data collection (paper 000, Algorithm 1 step 1).

A pseudo-random binary sequence (PRBS): every ``hold_s`` the target jumps to +-``amplitude_rad``
(seeded, so a collection run is reproducible), and the added signal follows the target at most at
``rate_limit_rad_s``. The ramp matters physically: an instant 0.01 rad jump of the forearm makes
the bottle lose contact for a frame in simulation, while the ramped PRBS keeps it on. Combined
with the closed loop's own noise-driven inputs this makes ``u`` persistently exciting
(Definition 1), which :func:`tactile_servo.core.bottle.hankel.persistency_rank` checks on the
result.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tactile_servo.core.config import param

__all__ = ["ExcitationConfig", "PrbsExcitation"]


@dataclass
class ExcitationConfig:
    amplitude_rad: float = param(0.0, "PRBS amplitude added to the command (0: off)", unit="rad",
                                 low=0.0, high=0.2)
    hold_s: float = param(0.2, "time between PRBS switches", unit="s", low=1e-3, high=10.0)
    rate_limit_rad_s: float = param(0.6, "how fast the added signal follows a switch",
                                    unit="rad/s", low=1e-3, high=100.0)
    start_s: float = param(0.0, "time (since the first sample) the excitation starts", unit="s",
                           low=0.0, high=1e6)
    seed: int = param(0, "seed of the PRBS", low=0, high=2**31 - 1, integer=True)


class PrbsExcitation:
    """Call :meth:`value` with the time since the first sample; returns the signal to add."""

    def __init__(self, config: ExcitationConfig):
        self.config = config
        self._rng = np.random.default_rng(config.seed)
        self._switch_index = -1
        self._target = 0.0
        self._value = 0.0
        self._last_t: float | None = None

    def value(self, t_s: float) -> float:
        cfg = self.config
        if cfg.amplitude_rad == 0.0 or t_s < cfg.start_s:
            self._last_t = t_s
            return self._value
        index = int((t_s - cfg.start_s) // cfg.hold_s)
        while self._switch_index < index:  # one draw per switch, whatever the sample rate
            self._switch_index += 1
            self._target = cfg.amplitude_rad * float(self._rng.choice([-1.0, 1.0]))
        dt = 0.0 if self._last_t is None else max(t_s - self._last_t, 0.0)
        self._last_t = t_s
        step = cfg.rate_limit_rad_s * dt
        self._value += float(np.clip(self._target - self._value, -step, step))
        return self._value
