"""The tactile velocity over frames (paper 000, eq. 2, Fig. 4), no ROS.

``c_dot = (c(t) - c(t-1)) / (t - t_prev)`` using the features' stamps, optionally low-pass
filtered: the paper's 31st-order FIR, or a first-order filter.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from tactile_servo.core.config import param
from tactile_servo.core.errors import FrameError

__all__ = ["VelocityFilterConfig", "VelocityEstimator", "fir_lowpass"]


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
            if self._lowpass is None:
                self._lowpass = raw
            else:
                self._lowpass += a * (raw - self._lowpass)
            return self._lowpass
        if not self._raw:  # a new contact starts from rest: zeros before its first difference
            self._raw.extend([0.0] * (len(self.taps) - 1))
        self._raw.append(raw)
        return float(self.taps @ np.asarray(self._raw)[::-1])
