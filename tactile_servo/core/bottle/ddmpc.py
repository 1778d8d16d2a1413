"""Robust data-driven MPC (paper 000, section III, Algorithm 1). No ROS.

Data ``(u^p, y~^p)`` of length ``N`` (inputs ``m``, outputs ``p``, system order ``n``) define the
Hankel matrices of depth ``D = L + n`` (``n`` past samples + horizon ``L``). At time ``t`` the
problem (6)-(9) is

.. math::
    \\min_{h, \\sigma} \\sum_{k=0}^{L-1} \\|\\bar u_k - u^s\\|_R^2 + \\|\\bar y_k - y^s\\|_Q^2
      + r_\\Delta \\|\\bar u_k - \\bar u_{k-1}\\|^2
      + \\lambda_h \\bar\\varepsilon \\|h\\|^2 + \\lambda_\\sigma \\|\\sigma\\|^2

    \\text{s.t.}\\; \\bar u = H_D(u^p) h,\\; \\bar y + \\sigma = H_D(\\tilde y^p) h \\;(7),\\quad
    \\bar u_{[-n,-1]} = u_{[t-n,t-1]},\\; \\bar y_{[-n,-1]} = \\tilde y_{[t-n,t-1]} \\;(8),

    \\bar u_{[L-n,L-1]} = u^s,\\; \\bar y_{[L-n,L-1]} = y^s,\\; \\bar u_k \\in \\mathbb U \\;(9).

**Bound (10)** ``|sigma_k| <= eps_bar (1 + ||h||_1)`` is non-convex in ``(h, sigma)`` jointly (the
right-hand side is convex in ``h``, so the feasible set is not convex in general) and is *dropped*,
as the robust DDMPC literature does in practice: the ``lambda_sigma`` penalty keeps ``sigma`` small.
Because a diverging loop can hide in ``sigma`` while every solve reports success, each step reports
``max|sigma|`` against ``eps_bar (1 + ||h||_1)`` (``slack_ratio`` in :class:`DdmpcStep`).

**Eliminating sigma** (exact once (10) is dropped): ``sigma`` enters only its own penalty and the
output equalities, per sample and channel, so it is solved for in closed form:

* past samples (8): ``sigma_j = (H_y h)_j - y~_j``: cost ``lambda_sigma ((H_y h)_j - y~_j)^2``;
* terminal samples (9): ``sigma_j = (H_y h)_j - y^s``: cost ``lambda_sigma ((H_y h)_j - y^s)^2``
  (the stage term is 0 there);
* free samples: ``min_s q (a - s)^2 + lambda_sigma s^2`` with ``a = (H_y h)_j - y^s`` gives
  ``s* = q a / (q + lambda_sigma)`` and cost ``(q lambda_sigma / (q + lambda_sigma)) a^2``.

**Row-space reduction** (exact): ``h`` enters only through ``H h`` (``H = [H_u; H_y]``) and
``||h||^2``, so at the optimum it lies in the row space of ``H``; with an orthonormal basis ``V``
of that space, ``h = V z`` and ``||h|| = ||z||``. The QP then has ``min(N - L - n + 1,
(m + p)(L + n))`` variables (347 -> 162 at N = 400, L = 50); the benchmark checks it against the
unreduced formulation in cvxpy.

What remains is a dense QP in ``h`` (or ``z``) alone: Hessian, equality matrix and inequality matrix depend
only on the data and the weights and are built once; each step only changes the linear term (the
past outputs' targets) and the equality right-hand side (past inputs), and the solver warm-starts
from the previous solution (:mod:`tactile_servo.core.bottle.qp_solvers`: DAQP or proxsuite). Inputs
``U``: box ``|u| <= u_max`` and rate ``|u_k - u_k-1| <= du_max``, per input channel.

**Several inputs** (``m > 1``, beyond the paper's experiment: its section V says the method extends
to more dimensions with the same theory): the Hankel matrices stack the ``m`` channels per sample
(block rows, as eq. 5 writes them), ``R = r_input I``, the box and rate limits hold on every
channel and the outputs are ``m`` (position, velocity) pairs weighted ``q_position`` /
``q_velocity`` in turn.

**Scales and the input-increment cost.** The QP works on normalised signals: the outputs over
``y_scale`` and the inputs over ``input_scale_rad``, so that ``Q``, ``R`` and the slack's and
``h``'s weights are dimensionless and comparable. With the input in radians (``input_scale_rad``
1, the paper's cost as written) an input of 0.01 rad costs ``R`` 1e-4, and no ``R`` of order 1
can act against normalised outputs (``tactile-servo ddmpc-law`` shows each weight's effect on
the law). Beyond the paper, ``r_input_change`` weights the input's change from sample to sample,
``sum_k |u_k - u_k-1|^2`` over the horizon, from ``u_-1`` (the input in force, which (8) pins):
a cost on the command's rate that the paper's cost does not have (0: the paper's).

**Choices on the bottle** (docs/calibration.md): the paper's L = 50, N = 200 and 250 Hz (every
frame) are kept (``config/experiments/bottle_ddmpc.yaml``); the weights are tuned.
"""
from __future__ import annotations

import enum
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from tactile_servo.core.bottle.hankel import hankel, persistency_rank
from tactile_servo.core.bottle.qp_solvers import SOLVERS
from tactile_servo.core.config import ConfigError, param

__all__ = ["DdmpcConfig", "Dataset", "DatasetError", "DdmpcStep", "StepStatus", "Ddmpc"]


class DatasetError(ValueError):
    """The data cannot serve the controller (too short, not persistently exciting, ...)."""


@dataclass
class Dataset:
    """Past input-output data ``(u^p, y~^p)`` with how it was obtained.

    Sample ``k`` pairs the output ``y_k`` measured at the k-th control instant with the input
    ``u_k`` applied *before* it (from instant k-1 on), so the newest measurement is part of the
    initial condition (8) and the decision variable ``u_0`` is the input applied now.
    ``eps_bar`` is the output noise bound, one value per output channel (in its unit).
    ``quality`` records how the data were judged when they were made
    (:class:`tactile_servo.core.bottle.dataset_quality.DatasetQuality` as a dict: how much of
    the input the collector's law explains, the Hankel matrices' rank and conditioning).
    """

    u: np.ndarray  # (N, m)
    y: np.ndarray  # (N, p)
    rate_hz: float
    order: int
    eps_bar: np.ndarray  # (p,)
    source: str = ""
    quality: dict = field(default_factory=dict)

    def __post_init__(self):
        self.u = np.asarray(self.u, dtype=float).reshape(len(self.u), -1)
        self.y = np.asarray(self.y, dtype=float).reshape(len(self.y), -1)
        self.eps_bar = np.broadcast_to(np.asarray(self.eps_bar, dtype=float),
                                       (self.y.shape[1],)).copy()
        if len(self.u) != len(self.y):
            raise DatasetError(f"u has {len(self.u)} samples, y {len(self.y)}")
        for name, x in (("u", self.u), ("y", self.y), ("eps_bar", self.eps_bar)):
            if not np.all(np.isfinite(x)):
                raise DatasetError(f"dataset field '{name}' has NaN or inf values")

    def save(self, path) -> None:
        np.savez(path, u=self.u, y=self.y, rate_hz=self.rate_hz, order=self.order,
                 eps_bar=self.eps_bar, source=self.source,
                 quality=json.dumps(self.quality, sort_keys=True))

    @classmethod
    def load(cls, path) -> "Dataset":
        try:
            d = np.load(path, allow_pickle=False)
            fields = {k: d[k] for k in ("u", "y", "rate_hz", "order", "eps_bar", "source")}
            quality = json.loads(str(d["quality"])) if "quality" in d.files else {}
        except (OSError, KeyError, ValueError) as e:
            raise DatasetError(f"cannot read dataset {path}: {e}") from e
        if not isinstance(quality, dict):
            raise DatasetError(f"cannot read dataset {path}: its quality is not a mapping")
        return cls(fields["u"], fields["y"], float(fields["rate_hz"]), int(fields["order"]),
                   fields["eps_bar"], str(fields["source"]), quality)


# the cost's weights: squared in the QP, so a weight near the float range overflows it; far
# beyond any tuned value (the tuner's DDMPC space, studies/tune.py: up to 1e7)
WEIGHT_MAX = 1e9


@dataclass
class DdmpcConfig:
    horizon: int = param(50, "prediction horizon L (samples)", low=1, high=2000, integer=True)
    data_length: int = param(200, "samples N of the data used (the newest N of the dataset)",
                             low=2, high=100000, integer=True)
    # weights act on outputs normalised by y_scale and on inputs normalised by input_scale_rad
    # (dimensionless); chosen on the bottle (README)
    q_position: float = param(1.0, "Q weight of the normalised position error", low=0.0,
                              high=WEIGHT_MAX)
    q_velocity: float = param(0.1, "Q weight of the normalised velocity error", low=0.0,
                              high=WEIGHT_MAX)
    input_scale_rad: float = param(
        0.01, "normalisation of the input in the cost and the QP: R weighs u / input_scale_rad, "
        "as Q weighs the normalised outputs; 1: the paper's cost as written (R on u in rad, "
        "where R of order 1 is about 1e-4 of the output terms)", unit="rad", low=1e-6,
        high=1.0)
    r_input: float = param(0.1, "weight R of the normalised input's deviation from u^s",
                           low=0.0, high=WEIGHT_MAX)
    r_input_change: float = param(
        0.0, "weight of the normalised input's change between samples, sum over k = 0..L-1 of "
        "|u_k - u_k-1|^2 (u_-1: the input in force), beyond the paper; 0: the paper's cost",
        low=0.0, high=WEIGHT_MAX)
    lambda_h: float = param(1000.0, "lambda_h: regularisation of h (times the normalised "
                            "eps_bar)", low=0.0, high=WEIGHT_MAX)
    lambda_sigma: float = param(1.0e3, "lambda_sigma: penalty of the (normalised) slack",
                                low=0.0, high=WEIGHT_MAX)
    u_max_rad: float = param(0.25, "input box |alpha| <= u_max", unit="rad", low=0.0, high=1.5)
    du_max_rad: float = param(0.0133, "input rate |alpha_k - alpha_k-1| <= du_max per sample "
                              "(0.0133 at 150 Hz: the PID's 2 rad/s)", unit="rad", low=0.0,
                              high=1.5)
    steps_per_solve: int = param(1, "inputs applied per solve: 1 = receding horizon, n = the "
                                 "paper's multi-step scheme (Algorithm 1)", low=1, high=1000,
                                 integer=True)
    eps_abs: float = param(1e-7, "solver absolute tolerance (1e-6 can report success with a "
                           "first input off by 0.2 rad in proxsuite 0.8)", low=1e-12, high=1e-2)
    max_iter: int = param(1000, "solver iteration limit", low=1, high=1000000, integer=True)
    time_budget_s: float = param(0.003, "a solve slower than this counts as failed", unit="s",
                                 low=1e-5, high=10.0)
    solver: str = param("daqp", "QP solver: daqp (dual active set, the working set kept from "
                        "step to step: p99 0.09 ms, runs reproducible bit for bit) or proxsuite "
                        "(proximal ALM, warm started: p99 0.5 ms, its AVX2 build rounds "
                        "differently from process to process); bench ddmpc",
                        choices=("daqp", "proxsuite"))
    enforce_time_budget: bool = param(True, "fall back when a solve exceeds the budget; the "
                                      "experiment runner turns this off in lockstep, where a "
                                      "wall-clock limit would make results depend on machine "
                                      "load (over-budget solves are still reported)")


class StepStatus(enum.Enum):
    """How a control step's input came about."""

    SOLVED = "SOLVED"  # the QP was solved within the time budget
    SOLVED_OVER_TIME_BUDGET = "SOLVED_OVER_TIME_BUDGET"  # solved late, used (budget not enforced)
    PLAN = "PLAN"  # the next input of the last solve (multi-step scheme), no solve
    FALLBACK_SOLVER_FAILED = "FALLBACK_SOLVER_FAILED"  # no usable solution: fallback applied
    FALLBACK_OVER_TIME_BUDGET = "FALLBACK_OVER_TIME_BUDGET"  # solved too late: fallback applied
    FALLBACK_BAD_INPUT = "FALLBACK_BAD_INPUT"  # non-finite past inputs or outputs: fallback


@dataclass(frozen=True)
class DdmpcStep:
    """One control step's result and diagnostics."""

    u: np.ndarray  # (m,) the input to apply now
    ok: bool  # solved in time; False: the previous plan (or u^s) is applied (fallback)
    status: StepStatus
    solver_status: str  # proxsuite's own status of this step's solve ("" without a solve)
    iterations: int
    solve_time_s: float
    predicted_y: np.ndarray  # (L, p) predicted outputs (empty on fallback)
    planned_u: np.ndarray  # (L, m) planned inputs
    max_abs_sigma: float
    slack_ratio: float  # max|sigma| / (eps_bar (1 + ||h||_1)): > 1 violates bound (10)


class Ddmpc:
    """The controller for one dataset; call :meth:`step` once per sample with the newest
    measured output and the input applied last.

    ``y_scale`` (p,) normalises the outputs: the QP works on ``y / y_scale`` (and ``eps_bar /
    y_scale``), so ``q``, ``lambda_sigma`` and ``lambda_h`` are dimensionless and the problem is
    well scaled whatever the units (metres and m/s made the initial-condition slack so cheap
    that the plan ignored the measured state, and their squares made proxsuite fail).
    The inputs are normalised likewise by ``config.input_scale_rad`` inside the QP (the Hankel
    matrix, the equalities and the limits), so ``r_input`` and ``r_input_change`` are
    dimensionless too; everything this class takes and returns is in the inputs' own unit.
    """

    def __init__(self, dataset: Dataset, config: DdmpcConfig, u_s: np.ndarray,
                 y_s: np.ndarray, y_scale: np.ndarray | None = None):
        self.config = config
        self.clock = time.perf_counter  # times each solve against the budget (tests step it)
        n, L = dataset.order, config.horizon
        N = min(config.data_length, len(dataset.u))
        u_p = np.asarray(dataset.u[-N:], dtype=float).reshape(N, -1)
        y_p = np.asarray(dataset.y[-N:], dtype=float).reshape(N, -1)
        self.N = N  # the samples the Hankel matrices are built from
        self.m, self.p, self.n, self.L = u_p.shape[1], y_p.shape[1], n, L
        if config.steps_per_solve > n:
            raise ConfigError("steps_per_solve", config.steps_per_solve,
                              f"at most the order n = {n}")
        rank, needed = persistency_rank(u_p, L + 2 * n)
        if rank < needed:
            raise DatasetError(f"input data not persistently exciting of order L + 2n = "
                               f"{L + 2 * n}: Hankel rank {rank}, needed {needed} (N = {N})")
        self.dataset = dataset
        self.y_scale = np.ones(self.p) if y_scale is None else \
            np.broadcast_to(np.asarray(y_scale, dtype=float), (self.p,)).copy()
        if not np.all(self.y_scale > 0):
            raise ConfigError("y_scale", list(self.y_scale), "every scale must be > 0")
        self.eps_bar = float(np.max(dataset.eps_bar / self.y_scale))  # normalised noise bound
        self.u_scale = float(config.input_scale_rad)
        D = L + n
        self.Hu = hankel(u_p / self.u_scale, D)  # (m D, c), normalised
        self.Hy = hankel(y_p / self.y_scale, D)  # (p D, c), normalised
        self.data_columns = self.Hu.shape[1]
        # h enters the problem only through H h and ||h||^2, so its component outside the row
        # space of H = [H_u; H_y] is zero at the optimum: h = V z with V an orthonormal basis of
        # that row space is exact and cuts the QP from N - L - n + 1 variables to at most
        # (m + p)(L + n) (347 -> 162 at N = 400, L = 50)
        H = np.vstack([self.Hu, self.Hy])
        self.basis: np.ndarray | None = None
        if H.shape[1] > H.shape[0]:
            _, sv, Vt = np.linalg.svd(H, full_matrices=False)
            self.basis = Vt[sv > sv[0] * 1e-12].T  # (c, r)
            self.Hu, self.Hy = self.Hu @ self.basis, self.Hy @ self.basis
        self.cols = self.Hu.shape[1]  # QP variables (z, or h itself without the basis)
        self.u_s = np.broadcast_to(np.asarray(u_s, dtype=float), (self.m,)).copy()  # rad
        self.y_s = np.atleast_1d(np.asarray(y_s, dtype=float)) / self.y_scale
        self._build()
        self._plan: list[np.ndarray] = []  # inputs still to apply from the last solve
        self._safe_plan: list[np.ndarray] = []  # the last solved plan, for the fallback
        self._last_u = self.u_s.copy()

    # -- problem structure, built once ----------------------------------------------------------
    def _y_rows(self, j: int) -> np.ndarray:
        return self.Hy[j * self.p:(j + 1) * self.p]

    def _u_rows(self, first: int, count: int = 1) -> np.ndarray:
        """The rows of H_u for samples ``first .. first + count - 1`` (all channels)."""
        return self.Hu[first * self.m:(first + count) * self.m]

    def _build(self) -> None:
        cfg, n, L, m, p, c = self.config, self.n, self.L, self.m, self.p, self.cols
        lam = cfg.lambda_sigma
        # (position, velocity) per output pair; a lone output is a position
        q = np.array(([cfg.q_position, cfg.q_velocity] * p)[:p])
        self._q_weights = q
        w_free = q * lam / (q + lam) if lam > 0 else np.zeros(p)
        P = 2.0 * cfg.lambda_h * self.eps_bar * np.eye(c)
        g0 = np.zeros(c)
        g_input = np.zeros((c, m))  # the linear term's coefficients of u^s
        self._init_y_rows = []  # (row, p-vector weight) for the per-step linear term
        for j in range(n + L):
            k = j - n
            Y = self._y_rows(j)
            if k < 0:  # past samples: sigma_j = (H_y h)_j - y~_j
                P += 2.0 * lam * Y.T @ Y
                self._init_y_rows.append(Y)
                continue
            a_u = self._u_rows(j)  # (m, c)
            P += 2.0 * cfg.r_input * a_u.T @ a_u
            g_input += -2.0 * cfg.r_input * a_u.T
            if cfg.r_input_change > 0.0:  # u_k - u_k-1; u_-1 is pinned by the equalities (8)
                change = a_u - self._u_rows(j - 1)
                P += 2.0 * cfg.r_input_change * change.T @ change
            weight = np.full(p, lam) if k >= L - n else w_free
            P += 2.0 * (Y.T * weight) @ Y
            g0 += -2.0 * (Y.T * weight) @ self.y_s
        self.P = 0.5 * (P + P.T)
        self._g0_outputs, self._g_input = g0, g_input
        us = self.u_s / self.u_scale
        self.g0 = g0 + g_input @ us
        self._init_gain = -2.0 * lam * np.vstack(self._init_y_rows).T  # (c, n p)
        # equalities: past inputs (n m rows, rhs changes each step), terminal inputs = u^s
        self.A = np.vstack([self._u_rows(0, n), self._u_rows(L, n)])
        self.b = np.concatenate([np.zeros(n * m), np.tile(us, n)])
        # inequalities: box on u_0..u_L-1, rate between consecutive samples from u_-1
        box = self._u_rows(n, L)
        rate = box - self._u_rows(n - 1, L)
        self.C = np.vstack([box, rate])
        u_max, du_max = cfg.u_max_rad / self.u_scale, cfg.du_max_rad / self.u_scale
        self.l = np.concatenate([np.full(L * m, -u_max), np.full(L * m, -du_max)])
        self.u_ub = np.concatenate([np.full(L * m, u_max), np.full(L * m, du_max)])
        self.backend = SOLVERS[cfg.solver](self.P, self.A, self.C, self.l, self.u_ub,
                                           eps_abs=cfg.eps_abs, max_iter=cfg.max_iter)

    def linear_term(self, y_past: np.ndarray) -> np.ndarray:
        """The QP's linear term for past outputs ``y_past`` (n, p)."""
        y_past = np.asarray(y_past, dtype=float).reshape(self.n, -1) / self.y_scale
        # sum over the past samples j of -2 lambda_sigma Y_j' y_j, as one product
        return self.g0 + self._init_gain @ y_past.ravel()

    def qp_matrices(self, u_past: np.ndarray, y_past: np.ndarray):
        """(P, g, A, b, C, l, u) of the step's QP ``min 1/2 h'Ph + g'h`` (inputs normalised):
        for cross-checks."""
        b = self.b.copy()
        b[:self.n * self.m] = np.asarray(u_past, dtype=float).ravel() / self.u_scale
        return self.P, self.linear_term(y_past), self.A, b, self.C, self.l, self.u_ub

    def first_input(self, h: np.ndarray) -> np.ndarray:
        """The first planned input (m,) of a QP solution ``h``, in the input's unit."""
        return self._u_rows(self.n) @ h * self.u_scale

    # -- per step -----------------------------------------------------------------------------
    def solve(self, u_past: np.ndarray, y_past: np.ndarray):
        """Solve for past inputs ``u_past`` (n, m) and outputs ``y_past`` (n, p); returns
        (h or None, status, iterations, seconds)."""
        _, g, _, b, _, _, _ = self.qp_matrices(u_past, y_past)
        start = self.clock()
        h, status, iterations = self.backend.solve(g, b)
        seconds = self.clock() - start
        return h, status, iterations, seconds

    def predict(self, h: np.ndarray, y_past: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(planned u (L, m), predicted y (L, p), sigma (n + L, p)) for a solution ``h``; inputs
        and outputs in their units, sigma normalised by ``y_scale``."""
        n, L, p = self.n, self.L, self.p
        lam = self.config.lambda_sigma
        q = self._q_weights
        yh = (self.Hy @ h).reshape(n + L, p)
        sigma = np.empty_like(yh)
        sigma[:n] = yh[:n] - np.asarray(y_past).reshape(n, p) / self.y_scale
        free = yh[n:n + L - n] - self.y_s
        sigma[n:n + L - n] = q * free / (q + lam) if lam > 0 else free
        sigma[n + L - n:] = yh[n + L - n:] - self.y_s
        planned = (self._u_rows(n, L) @ h).reshape(L, self.m) * self.u_scale
        return planned, (yh - sigma)[n:] * self.y_scale, sigma

    def step(self, u_past: np.ndarray, y_past: np.ndarray,
             forced_fault: StepStatus | None = None) -> DdmpcStep:
        """The input to apply now, from the last ``n`` applied inputs and measured outputs.

        Multi-step scheme: a solve every ``steps_per_solve`` samples, its first inputs applied in
        turn. Fallback (solver failure, time budget): the rest of the last safe plan, then u^s
        approached at the rate limit. The result is always finite and within the input limits.
        ``forced_fault`` (fault injection) makes this solve fail as if the solver had failed
        (``FALLBACK_SOLVER_FAILED``, no solve) or run out of time (``FALLBACK_OVER_TIME_BUDGET``:
        solved, then treated as too late whatever ``enforce_time_budget`` says).
        """
        cfg = self.config
        u_past = np.asarray(u_past, dtype=float).reshape(self.n, self.m)
        y_past = np.asarray(y_past, dtype=float).reshape(self.n, self.p)
        # checked before a queued input is taken: bad input never passes as "PLAN"
        if not (np.all(np.isfinite(u_past)) and np.all(np.isfinite(y_past))):
            return self._fallback(StepStatus.FALLBACK_BAD_INPUT, "", 0, 0.0)
        if self._plan:
            u = self._plan.pop(0)
            return self._result(u, True, StepStatus.PLAN, "", 0, 0.0, np.zeros((0, self.p)),
                                np.zeros((0, self.m)), math.nan, math.nan)
        if forced_fault is StepStatus.FALLBACK_SOLVER_FAILED:
            return self._fallback(forced_fault, "forced", 0, 0.0)
        h, solver_status, iters, seconds = self.solve(u_past, y_past)
        if forced_fault is StepStatus.FALLBACK_OVER_TIME_BUDGET:
            return self._fallback(forced_fault, f"forced ({solver_status})", iters, seconds)
        over_budget = seconds > cfg.time_budget_s
        if h is None:
            return self._fallback(StepStatus.FALLBACK_SOLVER_FAILED, solver_status, iters,
                                  seconds)
        if over_budget and cfg.enforce_time_budget:
            return self._fallback(StepStatus.FALLBACK_OVER_TIME_BUDGET, solver_status, iters,
                                  seconds)
        status = StepStatus.SOLVED_OVER_TIME_BUDGET if over_budget else StepStatus.SOLVED
        planned, predicted, sigma = self.predict(h, y_past)
        planned = np.clip(planned, -cfg.u_max_rad, cfg.u_max_rad)
        h_data = h if self.basis is None else self.basis @ h  # the paper's h
        bound = self.eps_bar * (1.0 + float(np.abs(h_data).sum()))
        max_sigma = float(np.abs(sigma).max())
        self._safe_plan = list(planned)
        self._plan = list(planned[1:cfg.steps_per_solve])
        return self._result(planned[0], True, status, solver_status, iters, seconds,
                            predicted, planned, max_sigma,
                            max_sigma / bound if bound > 0 else math.inf)

    def reset(self) -> None:
        """Forget the queued and the safe plan; the last input returns to u^s (the solver's
        warm start is kept: it only speeds up the next solve)."""
        self.clear_plan()
        self._safe_plan = []
        self._last_u = self.u_s.copy()

    def clear_plan(self) -> None:
        """Drop the inputs still queued from the last solve (their initial condition is gone,
        e.g. after a lost contact); the next step solves afresh."""
        self._plan = []

    def set_equilibrium_input(self, u_s) -> None:
        """Move the equilibrium input ``u^s`` (m,) (stage cost and terminal constraint (9));
        the Hessian and the constraint matrices do not depend on it, so nothing is refactored."""
        self.u_s = np.broadcast_to(np.asarray(u_s, dtype=float), (self.m,)).copy()
        us = self.u_s / self.u_scale
        self.g0 = self._g0_outputs + self._g_input @ us
        self.b[self.n * self.m:] = np.tile(us, self.n)

    def set_last_input(self, u) -> None:
        """Tell the controller the input (m,) actually in force (rate limits start from it)."""
        self._last_u = np.broadcast_to(np.asarray(u, dtype=float), (self.m,)).copy()

    def take_over_from(self, other: "Ddmpc") -> None:
        """Continue where ``other`` (the same loop, older data) left off: last input, safe plan."""
        self._last_u = other._last_u.copy()
        self._safe_plan = list(other._safe_plan)

    def _fallback(self, status: StepStatus, solver_status: str, iters: int,
                  seconds: float) -> DdmpcStep:
        plan = self._safe_plan
        if len(plan) > 1:
            plan.pop(0)
            u = plan[0]
        else:
            du = self.config.du_max_rad
            u = self._last_u + np.clip(self.u_s - self._last_u, -du, du)
        self._plan = []
        return self._result(u, False, status, solver_status, iters, seconds,
                            np.zeros((0, self.p)), np.zeros((0, self.m)), math.nan, math.nan)

    def _result(self, u, ok, status, solver_status, iters, seconds, predicted, planned,
                max_sigma, ratio):
        cfg = self.config
        # never beyond the limits, whatever happened upstream
        u = np.minimum(np.maximum(np.asarray(u, dtype=float), self._last_u - cfg.du_max_rad),
                       self._last_u + cfg.du_max_rad)
        u = np.minimum(np.maximum(u, -cfg.u_max_rad), cfg.u_max_rad)
        self._last_u = u
        return DdmpcStep(u, ok, status, solver_status, iters, seconds, predicted, planned,
                         max_sigma, ratio)

