"""Whether a DDMPC dataset shows the plant or the controller that collected it (paper 000,
Algorithm 1 step 1, Definition 1). No ROS.

Lemma 1 needs inputs that are persistently exciting (the rank of their Hankel matrix). Full rank
is not enough with noise: in data collected in closed loop the input is mostly the collector's
answer to the measured outputs, and a data-driven predictor then learns that answer (the input
and the outputs move together because one is computed from the other) instead of the plant's
response. Two numbers say how much of the input the collector explains, for a collector of paper
000's kind (an incremental PID per input channel): ``collector_share``, the ``R^2`` of the input
increments ``u_k+1 - u_k`` regressed on the incremental PID's regressors at the instant before
(the position and velocity increments and the position error of every output pair), the
collector's law in its own form. An excitation that dominates the input keeps it low. It bounds
the collector's part from above: the plant's own answer to the input also correlates with the
input's next increment (a ramped PRBS's increments persist for several samples), so data
collected open loop, with no collector at all, still show a share above zero.

The Hankel matrices' conditioning says how well the data separate directions: the input's
(depth ``L + 2n``: Definition 1 for what the controller needs) and the joint data's
``[H_u; H_y]`` (depth ``L + n``, each channel scaled by its RMS), the smallest singular value
over the largest.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from tactile_servo.core.bottle.hankel import hankel, persistency_rank

__all__ = ["DatasetQuality", "dataset_quality", "collector_share"]


@dataclass(frozen=True)
class DatasetQuality:
    collector_share: float  # R^2 of the input increments on the incremental PID's regressors
    collector_gains: list[list[float]]  # per input: the fitted increment law's coefficients
    input_hankel_depth: int  # L + 2 n
    input_hankel_rank: int
    input_hankel_rank_needed: int
    input_hankel_inverse_condition: float  # sigma_min / sigma_max of H_{L+2n}(u)
    data_hankel_inverse_condition: float  # of [H_u; H_y] at depth L + n, channels scaled

    def as_dict(self) -> dict:
        return asdict(self)


def _r_squared(target: np.ndarray, regressors: np.ndarray) -> tuple[float, np.ndarray]:
    """(R^2 pooled over the target's columns, coefficients (regressors, columns))."""
    coef, *_ = np.linalg.lstsq(regressors, target, rcond=None)
    residual = target - regressors @ coef
    total = float(np.sum((target - target.mean(axis=0)) ** 2))
    return (1.0 - float(np.sum(residual ** 2)) / total if total > 0 else 0.0), coef


def collector_share(u: np.ndarray, y: np.ndarray) -> tuple[float, np.ndarray]:
    """(share, the fitted increment law's coefficients (m, 3 p / 2)) of data ``u`` (N, m), ``y``
    (N, p) with ``y`` in (position, velocity) pairs and ``u_k`` the input in force before
    ``y_k`` (the :class:`~tactile_servo.core.bottle.ddmpc.Dataset` convention): the collector
    answered ``y_k`` with ``u_k+1``. Coefficients per output pair: position increment, velocity
    increment, position."""
    u = np.asarray(u, dtype=float).reshape(len(u), -1)
    y = np.asarray(y, dtype=float).reshape(len(y), -1)
    position, velocity = y[:, 0::2], y[:, 1::2]
    du = u[2:] - u[1:-1]  # du_k+1 on (dc_k, dv_k, e_k), k = 1 .. N-2
    increments = np.column_stack([np.diff(position, axis=0)[:-1], np.diff(velocity, axis=0)[:-1],
                                  position[1:-1]])
    share, coef = _r_squared(du, increments)
    return share, coef.T


def _inverse_condition(matrix: np.ndarray) -> float:
    sv = np.linalg.svd(matrix, compute_uv=False)
    return float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0


def dataset_quality(u: np.ndarray, y: np.ndarray, order: int, horizon: int) -> DatasetQuality:
    """The figures above for data ``u`` (N, m), ``y`` (N, p) of order ``n`` used at horizon
    ``L``."""
    u = np.asarray(u, dtype=float).reshape(len(u), -1)
    y = np.asarray(y, dtype=float).reshape(len(y), -1)
    share, coef = collector_share(u, y)
    depth = horizon + 2 * order
    rank, needed = persistency_rank(u, depth)

    def rms(x):
        r = np.sqrt(np.mean(x ** 2, axis=0))
        return np.where(r > 0, r, 1.0)

    joint = np.vstack([hankel(u / rms(u), horizon + order), hankel(y / rms(y), horizon + order)])
    return DatasetQuality(share, coef.tolist(), depth, rank, needed,
                          _inverse_condition(hankel(u, depth)), _inverse_condition(joint))
