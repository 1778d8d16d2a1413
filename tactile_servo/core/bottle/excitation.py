"""Excitation added to a controller's command for data collection (paper 000, Algorithm 1 step 1).

Two signals, seeded so that a collection run is reproducible:

* a pseudo-random binary sequence (``kind: prbs``): every ``hold_s`` the target jumps to
  +-``amplitude_rad``, and the added signal follows the target at most at ``rate_limit_rad_s``.
  The ramp matters physically: an instant 0.01 rad jump of the forearm makes the bottle lose
  contact for a frame in simulation, while the ramped PRBS keeps it on;
* a multisine (``kind: multisine``): ``components`` sines of equal amplitude at frequencies
  spaced evenly on a log scale over ``[low_hz, high_hz]``, random phases, scaled so that the sum
  peaks at ``amplitude_rad`` over its first ``MULTISINE_SPAN_S``; its power is spread over the
  band where the plant is to be seen, instead of the PRBS's sinc-shaped spectrum.

Combined with the closed loop's own noise-driven inputs either makes ``u`` persistently exciting
(Definition 1), which :func:`tactile_servo.core.bottle.hankel.persistency_rank` checks on the
result; whether the excitation or the collector's feedback dominates the data is measured by
:mod:`tactile_servo.core.bottle.dataset_quality`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tactile_servo.core.config import ConfigError, param

__all__ = ["ExcitationConfig", "PrbsExcitation", "MultisineExcitation", "excitation_signal",
           "MULTISINE_SPAN_S"]

MULTISINE_SPAN_S = 20.0  # the multisine's peak is normalised over this span


@dataclass
class ExcitationConfig:
    kind: str = param("prbs", "the signal: prbs (ramped binary sequence) or multisine",
                      choices=("prbs", "multisine"))
    amplitude_rad: float = param(0.0, "PRBS amplitude, or the multisine's peak, added to the "
                                 "command (0: off)", unit="rad", low=0.0, high=0.2)
    hold_s: float = param(0.2, "time between PRBS switches", unit="s", low=1e-3, high=10.0)
    rate_limit_rad_s: float = param(0.6, "how fast the added PRBS follows a switch",
                                    unit="rad/s", low=1e-3, high=100.0)
    low_hz: float = param(0.5, "the multisine's lowest frequency", unit="Hz", low=0.01,
                          high=100.0)
    high_hz: float = param(8.0, "the multisine's highest frequency", unit="Hz", low=0.01,
                           high=100.0)
    components: int = param(12, "the multisine's number of sines", low=1, high=200,
                            integer=True)
    start_s: float = param(0.0, "time (since the first sample) the excitation starts", unit="s",
                           low=0.0, high=1e6)
    seed: int = param(0, "seed of the PRBS's signs or the multisine's phases", low=0,
                      high=2**31 - 1, integer=True)

    def check(self):
        if self.kind == "multisine" and self.low_hz > self.high_hz:
            raise ConfigError("low_hz", self.low_hz, f"at most high_hz = {self.high_hz}")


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


class MultisineExcitation:
    """Call :meth:`value` with the time since the first sample; returns the signal to add.

    Scaled so that its peak over its first ``MULTISINE_SPAN_S`` is ``amplitude_rad`` (later
    peaks can be larger). It is not ramped in: at ``start_s`` it steps to its phases' sum, as it
    was measured (docs/ddmpc_data.md)."""

    def __init__(self, config: ExcitationConfig):
        self.config = config
        rng = np.random.default_rng(config.seed)
        k = config.components
        self.frequencies_hz = (np.geomspace(config.low_hz, config.high_hz, k) if k > 1
                               else np.array([config.low_hz]))
        self.phases = rng.uniform(0.0, 2.0 * math.pi, k)
        t = np.arange(0.0, MULTISINE_SPAN_S, 1e-3)
        peak = float(np.abs(self._sum(t)).max())
        self._scale = config.amplitude_rad / peak if peak > 0 else 0.0

    def _sum(self, t_s) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)[..., None]
        return np.sin(2.0 * math.pi * self.frequencies_hz * t + self.phases).sum(axis=-1)

    def value(self, t_s: float) -> float:
        cfg = self.config
        if cfg.amplitude_rad == 0.0 or t_s < cfg.start_s:
            return 0.0
        return float(self._scale * self._sum(t_s - cfg.start_s))


def excitation_signal(config: ExcitationConfig) -> PrbsExcitation | MultisineExcitation:
    """The excitation ``config`` describes."""
    return MultisineExcitation(config) if config.kind == "multisine" else PrbsExcitation(config)
