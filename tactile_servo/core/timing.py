"""Durations kept over a bounded window of the newest samples, summarised as percentiles.

Real-time figures (the simulator's loop latency, each node's callback time) are reported once a
second over the last ``size`` samples, so memory and the summary's cost stay flat however long
the run. The samples live in a preallocated ring buffer: adding one allocates nothing, and a
summary reads the array as it is (a deque of 15 000 floats took ~1 ms to turn into an array,
once a second, in the thread of the loop it measures).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["DurationWindow"]


class DurationWindow:
    """The newest ``size`` durations [s]; :meth:`summary` gives p50, p99 and max in ms."""

    def __init__(self, size: int):
        self._ring = np.empty(size)
        self._next = 0  # where the next sample goes
        self._count = 0

    def add(self, seconds: float) -> None:
        self._ring[self._next] = seconds
        self._next = (self._next + 1) % len(self._ring)
        self._count = min(self._count + 1, len(self._ring))

    def __len__(self) -> int:
        return self._count

    @property
    def values(self) -> np.ndarray:
        """The samples kept, oldest first (a copy)."""
        if self._count < len(self._ring):
            return self._ring[:self._count].copy()
        return np.roll(self._ring, -self._next)

    def _kept(self) -> np.ndarray:
        """The samples kept, in no particular order (a view: for order-free statistics)."""
        return self._ring[:self._count]

    def percentile_ms(self, q: float) -> float:
        """The q-th percentile in ms (NaN while empty)."""
        return self.percentiles_ms([q])[0]

    def percentiles_ms(self, qs: list[float]) -> list[float]:
        """Several percentiles in ms from one pass over the samples (NaN while empty)."""
        if not self._count:
            return [math.nan] * len(qs)
        return [float(v) for v in np.percentile(self._kept(), qs) * 1e3]

    def summary(self, prefix: str) -> dict[str, float]:
        """``<prefix>_p50_ms``, ``<prefix>_p99_ms``, ``<prefix>_max_ms`` (NaN while empty)."""
        if not self._count:
            return {f"{prefix}_{k}_ms": math.nan for k in ("p50", "p99", "max")}
        v = self._kept()
        p50, p99 = np.percentile(v, [50, 99]) * 1e3
        return {f"{prefix}_p50_ms": float(p50), f"{prefix}_p99_ms": float(p99),
                f"{prefix}_max_ms": float(v.max() * 1e3)}
