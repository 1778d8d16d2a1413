"""Block Hankel matrices and persistency of excitation (paper 000, section III, Definition 1)."""
from __future__ import annotations

import numpy as np

__all__ = ["hankel", "persistency_rank"]


def hankel(x: np.ndarray, depth: int) -> np.ndarray:
    """Block Hankel matrix ``H_depth(x)`` of a sequence ``x`` (N, q): shape
    (q depth, N - depth + 1), block row ``i`` holds ``x_i ... x_{N-depth+i}``."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    n, q = x.shape
    cols = n - depth + 1
    if cols < 1:
        raise ValueError(f"{n} samples cannot fill a Hankel matrix of depth {depth}")
    return np.concatenate([x[i:i + cols].T for i in range(depth)], axis=0)


def persistency_rank(u: np.ndarray, order: int) -> tuple[int, int]:
    """(rank of H_order(u), rank needed m * order): Definition 1."""
    u = np.asarray(u, dtype=float).reshape(len(u), -1)
    H = hankel(u, order)
    return int(np.linalg.matrix_rank(H)), u.shape[1] * order
