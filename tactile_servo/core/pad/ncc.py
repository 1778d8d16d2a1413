"""How alike two pressure images are: the Jacobian servo's step switching rule (paper 001)."""
from __future__ import annotations

import math

import numpy as np

from tactile_servo.core.errors import FrameError

__all__ = ["normalized_cross_correlation"]


def normalized_cross_correlation(a: np.ndarray, b: np.ndarray,
                                 mask: np.ndarray | None = None) -> float:
    """Zero-mean normalised cross-correlation of two pressure images over ``mask`` (all cells
    by default): 1 for images equal up to gain and offset, 0 for unrelated ones. 0 if either
    image is constant."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise FrameError("image", f"shapes differ: {a.shape} and {b.shape}")
    if mask is not None:
        a, b = a[mask], b[mask]
    a, b = a - a.mean(), b - b.mean()
    denom = math.sqrt(float(a.ravel() @ a.ravel()) * float(b.ravel() @ b.ravel()))
    return float(a.ravel() @ b.ravel()) / denom if denom > 0.0 else 0.0
