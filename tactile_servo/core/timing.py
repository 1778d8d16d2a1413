"""Durations kept over a bounded window of the newest samples, summarised as percentiles.

Real-time figures (the simulator's loop latency, each node's callback time) are reported once a
second over the last ``size`` samples, so memory and the summary's cost stay flat however long
the run.
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np

__all__ = ["DurationWindow"]


class DurationWindow:
    """The newest ``size`` durations [s]; :meth:`summary` gives p50, p99 and max in ms."""

    def __init__(self, size: int):
        self.values: deque[float] = deque(maxlen=size)

    def add(self, seconds: float) -> None:
        self.values.append(seconds)

    def __len__(self) -> int:
        return len(self.values)

    def percentile_ms(self, q: float) -> float:
        """The q-th percentile in ms (NaN while empty)."""
        return float(np.percentile(np.asarray(self.values), q) * 1e3) if self.values else math.nan

    def summary(self, prefix: str) -> dict[str, float]:
        """``<prefix>_p50_ms``, ``<prefix>_p99_ms``, ``<prefix>_max_ms`` (NaN while empty)."""
        if not self.values:
            return {f"{prefix}_{k}_ms": math.nan for k in ("p50", "p99", "max")}
        v = np.asarray(self.values) * 1e3
        p50, p99 = np.percentile(v, [50, 99])
        return {f"{prefix}_p50_ms": float(p50), f"{prefix}_p99_ms": float(p99),
                f"{prefix}_max_ms": float(v.max())}
