"""The system order n of a DDMPC dataset, from the singular values of its Hankel matrices.

Paper 000 (section III) needs an upper bound of the order ``n`` of the unknown LTI system
behind the data ``(u, y)`` (``m`` inputs, ``p`` outputs). Noise-free, the Hankel matrix of the
joint data of depth ``D`` has rank ``m D + n`` (the fundamental lemma, for persistently exciting
inputs), but the measurement noise fills every direction, and the inputs' share ``m D`` hides
the state's. The subspace-identification form of the same fact separates the two: with ``s``
past and ``s`` future block rows (``U_p, Y_p, U_f, Y_f``) and ``W_p = [U_p; Y_p]``, the oblique
projection of the future outputs along the future inputs onto the past data

.. math::
    O = Y_f /_{U_f} W_p = (Y_f \\Pi^\\perp_{U_f}) (W_p \\Pi^\\perp_{U_f})^\\dagger W_p
    = \\Gamma_s X_f

is the extended observability matrix times the states (van Overschee and De Moor, N4SID): rank
``n`` noise-free. With noise every singular value is lifted. Two rules bound ``n``:

* the **noise floor**: what the same projection makes of the inputs and white noise of the
  measured noise level alone; only the leading singular values above ``floor_factor`` times the
  floor's can be states (a mode within the noise cannot be identified from these data). Coloured
  noise (a filtered velocity, a sensor's lag) lifts more singular values above a white floor, so
  this bound alone overestimates;
* the **gap**: among the orders the floor allows, ``n`` is where ``sigma_n / sigma_{n+1}`` is
  largest, from ``min_order`` on: with ``p`` outputs that are not multiples of one another
  (a position and a velocity) the state has at least ``p`` dimensions, and a dominant first
  mode (``sigma_1 / sigma_2`` large) says nothing about the others.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tactile_servo.core.bottle.hankel import hankel

__all__ = ["OrderEstimate", "estimate_order"]


@dataclass(frozen=True)
class OrderEstimate:
    """The order chosen and what it was chosen from."""

    order: int
    singular_values: np.ndarray  # of O, largest first
    floor: np.ndarray  # the same projection's singular values for noise alone
    block_rows: int  # s

    def __repr__(self) -> str:
        sv = ", ".join(f"{v:.3g}" for v in self.singular_values[:10])
        return (f"OrderEstimate(order={self.order}, floor={self.floor[0]:.3g}.., block_rows="
                f"{self.block_rows}, singular_values=[{sv}, ...])")


def _remove_row_space(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a Pi_b^perp``: ``a`` minus its projection onto the row space of ``b``."""
    coef, *_ = np.linalg.lstsq(b.T, a.T, rcond=None)
    return a - (b.T @ coef).T


def _projection_singular_values(u: np.ndarray, y: np.ndarray, s: int) -> np.ndarray:
    cols = len(u) - 2 * s + 1
    # s past and s future block rows, the same cols columns each
    u_past, u_future = hankel(u[:-s], s), hankel(u[s:], s)
    y_past, y_future = hankel(y[:-s], s), hankel(y[s:], s)
    w_past = np.vstack([u_past, y_past])
    yf_perp = _remove_row_space(y_future, u_future)
    wp_perp = _remove_row_space(w_past, u_future)
    oblique = yf_perp @ np.linalg.pinv(wp_perp) @ w_past
    return np.linalg.svd(oblique / np.sqrt(cols), compute_uv=False)


def estimate_order(u: np.ndarray, y: np.ndarray, noise_std: np.ndarray, block_rows: int = 10,
                   max_order: int = 10, min_order: int = 1, floor_factor: float = 2.0,
                   seed: int = 0) -> OrderEstimate:
    """The order of the system behind ``u`` (N, m) and ``y`` (N, p), see the module docstring.

    ``noise_std`` (p,): the outputs' measurement noise. The noise floor is the singular values
    of the same projection applied to ``u`` and white noise of that std alone (seeded); ``n``
    is the largest gap from ``min_order`` up to the number of leading singular values above
    ``floor_factor`` times the floor's.
    Each channel is scaled by the RMS of its data first (the order does not depend on units);
    the data are deviations from an equilibrium and are not centred (a mean removed from LTI
    data is an affine term: one more singular value).
    """
    u = np.asarray(u, dtype=float).reshape(len(u), -1)
    y = np.asarray(y, dtype=float).reshape(len(y), -1)
    noise_std = np.broadcast_to(np.asarray(noise_std, dtype=float), (y.shape[1],))
    if len(u) != len(y):
        raise ValueError(f"u has {len(u)} samples, y {len(y)}")
    s = int(block_rows)
    if s * y.shape[1] <= max_order:
        raise ValueError(f"{s} block rows of {y.shape[1]} outputs cannot show {max_order} states")
    if len(u) - 2 * s + 1 < 4 * s * (u.shape[1] + y.shape[1]):
        raise ValueError(f"{len(u)} samples are too few for {s} block rows")

    def rms(x):
        r = np.sqrt(np.mean(x ** 2, axis=0))
        return np.where(r > 0, r, 1.0)

    u_scale, y_scale = rms(u), rms(y)
    sv = _projection_singular_values(u / u_scale, y / y_scale, s)
    noise = np.random.default_rng(seed).standard_normal(y.shape) * noise_std
    floor = _projection_singular_values(u / u_scale, noise / y_scale, s)
    above = sv[:max_order] > np.maximum(floor_factor * floor[:max_order], 1e-9 * sv[0])
    allowed = int(np.argmin(above)) if not above.all() else max_order
    lo, hi = min_order, max(allowed, min_order)
    ratios = sv[lo - 1:hi] / np.maximum(sv[lo:hi + 1], 1e-300)  # sigma_i / sigma_i+1, i = lo..hi
    n = lo + int(np.argmax(ratios))
    return OrderEstimate(n, sv, floor, s)
