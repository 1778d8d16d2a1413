"""The tactile Jacobian of paper 001: its initial estimate and its online update. No ROS.

The pad's pressure image ``p`` (n tactels, flattened) depends on the robot's pose ``r`` (m DoF:
y, z, roll about x); the tactile Jacobian ``J_t`` (n x m) maps pose changes to image changes,
``dp = J_t dr`` (eq. 2, 14).

**Initial Jacobian** (eq. 13-20, :func:`initial_jacobian`): from N >= m probe motions ``dr_k`` and
the image changes ``dp_k`` they caused, stacked as rows of ``R`` (N x m) and ``P`` (N x n),
``P = R J_t^T`` (eq. 19) is solved in the least-squares sense, ``J_t^T = R^+ P`` (eq. 20).

**Online update** (eq. 11-12, :class:`JacobianEstimator`): after each control step with input
``u(k)`` (the pose increment commanded, ``T r_dot``, eq. 5) and the observed change
``dp(k) = p(k+1) - p(k)``, every row of the estimate moves along ``W u``::

    J(k+1) = J(k) + (dp(k) - J(k) u(k)) (W(k) u(k))^T / (rho + u(k)^T W(k) u(k))     (11)
    W(k+1) = (W(k) - W(k) u(k) u(k)^T W(k) / (rho + u(k)^T W(k) u(k))) / rho          (12)

with the forgetting factor ``0 < rho <= 1``. The printed eq. (12) reads ``W u^T W u`` in the
numerator, which is not an m x m matrix; the recursive-least-squares form above is the one the
weighted least squares of the paper's reference gives, and the one implemented. Eq. (11) is
Broyden's rank-one update weighted by ``W``, so ``J(k+1) u(k)`` moves towards ``dp(k)``.

Guards the paper does not spell out (all parameters of :class:`JacobianEstimatorConfig`): no
update when ``|u|`` is below ``min_step`` (the image change is then noise, and ``W`` would grow
by ``1/rho`` per step with nothing learnt: covariance wind-up); ``W``'s trace bounded by
``max_weight`` times m; and a reset to the initial estimate when the estimate becomes non-finite
or moves further than ``max_drift`` times its initial norm from it.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.errors import InputError

__all__ = ["JacobianError", "initial_jacobian", "JacobianFile", "JacobianEstimatorConfig", "UpdateStatus",
           "JacobianUpdate", "JacobianEstimator", "damped_pseudo_inverse"]


class JacobianError(InputError):
    """A Jacobian cannot be estimated or used; ``field`` names the cause."""


def initial_jacobian(dr: np.ndarray, dp: np.ndarray, max_condition: float = 1e6) -> np.ndarray:
    """Eq. (20): ``J_t = (R^+ P)^T`` from probe motions ``dr`` (N x m) and image changes ``dp``
    (N x n). JacobianError if there are fewer probes than DoF, non-finite data, or motions too
    alike to tell the DoF apart (condition number of R above ``max_condition``)."""
    R, P = np.atleast_2d(np.asarray(dr, dtype=float)), np.atleast_2d(np.asarray(dp, dtype=float))
    if R.shape[0] != P.shape[0]:
        raise JacobianError("probes", f"{R.shape[0]} motions but {P.shape[0]} image changes")
    if R.shape[0] < R.shape[1]:
        raise JacobianError("probes", f"{R.shape[0]} motions for {R.shape[1]} DoF: N >= m "
                                      f"needed (eq. 19)")
    if not (np.all(np.isfinite(R)) and np.all(np.isfinite(P))):
        raise JacobianError("probes", "non-finite motions or image changes")
    s = np.linalg.svd(R, compute_uv=False)
    if s[-1] <= 0.0 or s[0] / s[-1] > max_condition:
        raise JacobianError("probes", f"motions do not span the {R.shape[1]} DoF (condition "
                                      f"number {s[0] / s[-1] if s[-1] > 0 else math.inf:.3g})")
    return (np.linalg.pinv(R) @ P).T


@dataclass
class JacobianFile:
    """An initial Jacobian as the probe run wrote it (``tactile-servo probe-jacobian``): the
    matrix (n tactels x 3 DoF: y [kPa/m], z [kPa/m], roll [kPa/rad]), which DoF were probed
    (``y``: the paper's; columns not probed are zero) and where it came from."""

    J: np.ndarray
    dofs: str
    source: str

    def __post_init__(self):
        self.J = np.asarray(self.J, dtype=float)
        if self.J.ndim != 2 or self.J.shape[1] != 3 or not np.all(np.isfinite(self.J)) \
                or not np.any(self.J):
            raise JacobianError("J", f"a finite, non-zero n x 3 matrix, got shape {self.J.shape}")

    def save(self, path: str | Path) -> None:
        np.savez_compressed(path, J=self.J, dofs=self.dofs, source=self.source)

    @classmethod
    def load(cls, path: str | Path) -> "JacobianFile":
        try:
            with np.load(path, allow_pickle=False) as f:
                return cls(f["J"], str(f["dofs"]), str(f["source"]))
        except (OSError, KeyError, ValueError) as exc:
            raise JacobianError("file", f"cannot read a Jacobian from {path}: {exc}") from exc


def damped_pseudo_inverse(J: np.ndarray, damping: float) -> np.ndarray:
    """``(J^T J + damping^2 I)^-1 J^T`` (m x n): the pseudo-inverse of eq. (3)-(4), damped so
    that a nearly singular estimate does not command huge motions."""
    m = J.shape[1]
    return np.linalg.solve(J.T @ J + damping**2 * np.eye(m), J.T)


@dataclass
class JacobianEstimatorConfig:
    # rho and W(0): the paper gives no values. On the synthetic pad of test_tactile_jacobian,
    # rho = 0.9 completed the demonstration for W(0) from 1e2 to 1e6, rho = 0.99 and 1.0 failed
    # for all but one (z drifted: the NCC does not see depth); to be measured on the pad world
    rho: float = param(0.9, "forgetting factor rho of eq. (11)-(12) (1: no forgetting)",
                       low=1e-3, high=1.0)
    # W(0) ~ 1/|u|^2 for the pose increments of one frame (0.1-0.5 mm): with 1e4 the estimate
    # stayed where it started on the pad world (docs/jacobian_servo.md)
    initial_weight: float = param(1.0e8, "W(0) = this times the identity [1/(pose unit)^2]: "
                                  "how far the first updates may move the estimate", low=1e-12,
                                  high=1e15)
    min_step: float = param(1.0e-5, "no update for |u| below this (m or rad, per step)",
                            low=0.0, high=1.0)
    max_weight: float = param(1.0e10, "W's trace is kept below this times m", low=1e-12,
                              high=1e18)
    max_drift: float = param(20.0, "reset when |J - J(0)|_F exceeds this times |J(0)|_F",
                             low=0.0, high=1e9)
    max_unexplained: float = param(0.0, "beyond the paper (0 = every update, eq. 11-12): no "
                                   "update when the image change the estimate does not "
                                   "explain, |dp - J u|, exceeds this times the one it "
                                   "predicts, |J u| (a contact appearing is not the pad's "
                                   "motion)", low=0.0, high=1e6)

    def check(self):
        if self.max_weight < self.initial_weight:
            raise ConfigError("max_weight", self.max_weight, f">= initial_weight "
                                                             f"({self.initial_weight:g})")


class UpdateStatus(enum.Enum):
    UPDATED = "UPDATED"
    SKIPPED_SMALL_STEP = "SKIPPED_SMALL_STEP"  # |u| < min_step: nothing to learn from
    RESET_DIVERGED = "RESET_DIVERGED"  # non-finite or drifted too far: back to J(0), W(0)
    REJECTED_UNEXPLAINED = "REJECTED_UNEXPLAINED"  # the motion does not explain the change


@dataclass(frozen=True)
class JacobianUpdate:
    status: UpdateStatus
    change_norm: float  # |J(k+1) - J(k)|_F (0 when skipped)
    residual_norm: float  # |dp - J(k) u| before the update


class JacobianEstimator:
    """Eq. (11)-(12) around an initial estimate ``J0`` (n x m); see the module docstring."""

    def __init__(self, J0: np.ndarray, config: JacobianEstimatorConfig):
        J0 = np.asarray(J0, dtype=float)
        if J0.ndim != 2 or not np.all(np.isfinite(J0)) or not np.any(J0):
            raise JacobianError("initial_jacobian", f"an n x m finite, non-zero matrix, got "
                                                    f"shape {J0.shape}")
        self.J0 = J0.copy()
        self.config = config
        self.resets = 0
        self.reset()

    @property
    def shape(self) -> tuple[int, int]:
        return self.J0.shape

    def reset(self) -> None:
        self.J = self.J0.copy()
        self.W = self.config.initial_weight * np.eye(self.J0.shape[1])

    def update(self, dp: np.ndarray, u: np.ndarray) -> JacobianUpdate:
        """One step: the image changed by ``dp`` (n) after the pose increment ``u`` (m)."""
        cfg = self.config
        dp = np.asarray(dp, dtype=float).ravel()
        u = np.asarray(u, dtype=float).ravel()
        n, m = self.J.shape
        if dp.shape != (n,) or u.shape != (m,):
            raise JacobianError("update", f"dp of {n} and u of {m} values expected, got "
                                          f"{dp.shape} and {u.shape}")
        if not (np.all(np.isfinite(dp)) and np.all(np.isfinite(u))):
            raise JacobianError("update", "non-finite image change or input")
        with np.errstate(invalid="ignore", over="ignore"):  # a broken estimate: reset below
            residual = dp - self.J @ u
        if float(np.linalg.norm(u)) < cfg.min_step:
            return JacobianUpdate(UpdateStatus.SKIPPED_SMALL_STEP, 0.0,
                                  float(np.linalg.norm(residual)))
        if cfg.max_unexplained > 0 and np.all(np.isfinite(residual)) and \
                np.linalg.norm(residual) > cfg.max_unexplained * np.linalg.norm(self.J @ u):
            return JacobianUpdate(UpdateStatus.REJECTED_UNEXPLAINED, 0.0,
                                  float(np.linalg.norm(residual)))
        Wu = self.W @ u
        denom = cfg.rho + float(u @ Wu)
        with np.errstate(invalid="ignore", over="ignore"):
            change = np.outer(residual, Wu) / denom  # eq. (11), every row at once
            J = self.J + change
        W = (self.W - np.outer(Wu, Wu) / denom) / cfg.rho  # eq. (12), W symmetric
        W = 0.5 * (W + W.T)
        trace = float(np.trace(W))
        if trace > cfg.max_weight * m:
            W *= cfg.max_weight * m / trace
        drift = float(np.linalg.norm(J - self.J0))
        if not (np.all(np.isfinite(J)) and np.all(np.isfinite(W))
                and drift <= cfg.max_drift * float(np.linalg.norm(self.J0))):
            self.reset()
            self.resets += 1
            return JacobianUpdate(UpdateStatus.RESET_DIVERGED, math.nan,
                                  float(np.linalg.norm(residual)))
        self.J, self.W = J, W
        return JacobianUpdate(UpdateStatus.UPDATED, float(np.linalg.norm(change)),
                              float(np.linalg.norm(residual)))

    def condition(self) -> float:
        """Condition number of the estimate (the servo's status reports it)."""
        s = np.linalg.svd(self.J, compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0 else math.inf
