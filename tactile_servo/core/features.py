"""Tactile features from a pressure frame (paper 000, section II-C).

This module starts with the force-weighted centre of pressure (eq. 1); region selection,
velocity filters and the feature vector (eq. 2-3) build on it.
"""
from __future__ import annotations

import numpy as np

__all__ = ["centre_of_pressure"]


def centre_of_pressure(forces_n: np.ndarray, positions_m: np.ndarray,
                       threshold_n: float = 0.0) -> tuple[np.ndarray, float]:
    """Force-weighted centre of pressure, eq. (1): ``c = sum f_ij c_ij / sum f_ij`` over the
    tactels whose force exceeds ``threshold_n``.

    Returns ``(c, total force)``; ``c`` is NaN where no tactel exceeds the threshold.
    """
    forces_n = np.asarray(forces_n, dtype=float)
    weights = np.where(forces_n > threshold_n, forces_n, 0.0)
    total = float(weights.sum())
    if total <= 0.0:
        return np.full(positions_m.shape[1], np.nan), 0.0
    return weights @ positions_m / total, total
