"""``tactile-servo bench ddmpc``: time per DDMPC control step, ours against references.

For each (N, L), the same sequence of problems (initial conditions from consecutive windows of
the shipped dataset, the Hankel matrices from its newest N samples) is solved by

* ``proxsuite`` (ours, :class:`tactile_servo.core.bottle.ddmpc.Ddmpc`): sigma eliminated, h in the
  row space of the data (exact), everything that does not change per step built once, warm
  start; timed over ``Ddmpc.step`` (update of the linear term and equality right-hand side,
  solve, first input);
* ``daqp``: the same controller with ``solver: daqp`` (dual active set, the working set kept
  from step to step), timed the same way;
* ``osqp``: our reduced QP, factorised once, per step ``update(q, l, u)`` + warm start;
* ``cvxpy``: the straightforward formulation of eq. (6)-(9) with ``h`` and ``sigma`` as
  variables and the initial condition as parameters (default solver, warm start).

``max_abs_du0`` is the largest deviation of the first input from a tight reference (proxsuite
cold start on the same reduced QP, eps_abs = 1e-10) on every ``reference_every``-th step. The
reference's iterations double (50, 100, ...) until the first input changes by at most 1e-14 rad
from one to the next: the QP's equality constraints are inconsistent by about 1e-3 (noisy data),
so proxsuite never meets eps_abs and used to run its 100 000 iterations (9.4 s per problem at
N = 200, L = 50, 31 s at N = 400, L = 100), while its first input agrees with the final one to
4e-16 rad after 50. Times are wall clock per step on this
machine: median, p99, max. Rows go to ``--json`` as a list of dicts with fields ``solver``,
``N``, ``L``, ``m``, ``p``, ``p50_ms``, ``p99_ms``, ``max_ms``, ``max_abs_du0`` (and
``failures``).

Cases (``--case``): ``bottle`` (m = 1, p = 2: the shipped bottle dataset, N 200/400/800 x L
25/50/100, the controller's default weights and limits) and ``ball`` (m = 2, p = 4: the ball's
two-input dataset with ``config/experiments/ball_ddmpc.yaml``'s controller, its weights, limits
and past window n = 4, at N = 200, L = 50; the cvxpy formulation is written for one input and
is left out). On the ball's QP OSQP does not meet eps_abs = 1e-7 in 20 000 iterations (its dual
residual stalls near 1e-5) and the proxsuite reference took 78 s per problem, so that case's
OSQP row, and its reference, run at eps_abs = 1e-5 with OSQP's polishing asked for (it then
agrees with DAQP to 1e-10 rad on the first input, whether or not the polish succeeds). With several inputs
``max_abs_du0`` is the largest deviation over the first input's channels.
"""
from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np
from tqdm import tqdm

from tactile_servo.core.bottle.ddmpc import Dataset, DatasetError, Ddmpc, DdmpcConfig
from tactile_servo.core.bottle.ddmpc_servo import DdmpcServoConfig
from tactile_servo.core.bottle.hankel import hankel
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.ball_nodes import BallDdmpcControllerParams
from tactile_servo.spec.experiment import load_experiment
from tactile_servo.spec.arguments import COUNT

__all__ = ["measure", "add_arguments", "main"]


CASES = {  # case -> (dataset, default sizes, solvers, the experiment whose controller is used)
    "bottle": ("datasets/bottle_ddmpc.npz",
               ",".join(f"{n}x{l}" for n in (200, 400, 800) for l in (25, 50, 100)),
               ("proxsuite", "daqp", "osqp", "cvxpy"), None),
    "ball": ("datasets/ball_ddmpc.npz", "200x50", ("proxsuite", "daqp", "osqp"),
             "experiments/ball_ddmpc.yaml"),
}


def _controller_of(experiment: str | None) -> tuple[DdmpcConfig, int, tuple[float, float]]:
    """(QP configuration, past window n (0: the dataset's), (position, velocity) scales) of a
    ball experiment's DDMPC node (its ``ball_ddmpc_controller``), or the servo's defaults."""
    if experiment is None:
        base = DdmpcServoConfig()
        return base.ddmpc, 0, (base.position_scale_m, base.velocity_scale_m_s)
    exp = load_experiment(resolve_config_path(experiment))
    c = exp.config("ball_ddmpc_controller", BallDdmpcControllerParams).controller
    return c.ddmpc, c.order, (c.position_scale_m, c.velocity_scale_m_s)


def _problems(data: Dataset, n: int, steps: int):
    """(u_past (n, m), y_past) of consecutive windows of the dataset (closed-loop initial
    conditions)."""
    return [(data.u[k:k + n], data.y[k:k + n]) for k in range(steps)]


def _reference_u0(mpc: Ddmpc, u_past, y_past, settled_rad: float = 1e-14,
                  max_iter: int = 100000) -> np.ndarray:
    import proxsuite

    P, g, A, b, C, lo, up = mpc.qp_matrices(u_past, y_past)
    previous, iterations = None, 50
    while True:
        qp = proxsuite.proxqp.dense.QP(P.shape[0], A.shape[0], C.shape[0])
        qp.settings.eps_abs, qp.settings.eps_rel = 1e-10, 0.0
        qp.settings.max_iter = iterations
        qp.init(P, g, A, b, C, lo, up)
        qp.solve()
        u0 = mpc.first_input(qp.results.x)
        solved = str(qp.results.info.status).endswith("PROXQP_SOLVED")
        if solved or iterations >= max_iter or (
                previous is not None and np.abs(u0 - previous).max() <= settled_rad):
            return u0
        previous, iterations = u0, 2 * iterations


def _stats(times, du0, solver, N, L, failures, m=1, p=2):
    t = np.array(times) * 1e3
    return {"solver": solver, "N": N, "L": L, "m": m, "p": p, "p50_ms": float(np.median(t)),
            "p99_ms": float(np.percentile(t, 99)), "max_ms": float(t.max()),
            "max_abs_du0": float(max(d for d in du0 if d is not None)),
            "failures": int(failures)}


def _deviation(u0, r) -> float | None:
    """max |u0 - reference| where a reference was solved (None: none at this step)."""
    if r is None:
        return None
    u0 = np.asarray(u0, dtype=float)
    return float(np.abs(u0 - r).max()) if np.all(np.isfinite(u0)) else np.inf


def _ours(mpc_factory, problems, ref, solver="proxsuite"):
    mpc = mpc_factory(solver)
    times, du0, fails = [], [], 0
    for (u_past, y_past), r in zip(problems, ref):
        mpc.set_last_input(u_past[-1])
        start = time.perf_counter()
        step = mpc.step(u_past, y_past)
        times.append(time.perf_counter() - start)
        fails += not step.ok
        du0.append(_deviation(step.planned_u[0] if step.ok else np.nan, r))
    return times, du0, fails


OSQP_TIGHT = {"eps_abs": 1e-7, "polishing": False}  # the bottle's
OSQP_POLISHED = {"eps_abs": 1e-5, "polishing": True}  # the ball's (module doc)


def _polished_reference_u0(mpc: Ddmpc, u_past, y_past) -> np.ndarray:
    """The first input by OSQP, polished, cold started (the ball's reference)."""
    import osqp
    from scipy import sparse

    P, g, A, b, C, lo, up = mpc.qp_matrices(u_past, y_past)
    solver = osqp.OSQP()
    solver.setup(sparse.csc_matrix(np.triu(P)), g, sparse.csc_matrix(np.vstack([A, C])),
                 np.concatenate([b, lo]), np.concatenate([b, up]), eps_rel=0.0,
                 max_iter=20000, verbose=False, **OSQP_POLISHED)
    res = solver.solve(raise_error=False)
    return mpc.first_input(res.x) if res.info.status_val in (1, 2) else np.nan


def _osqp(mpc, problems, ref, settings=OSQP_TIGHT):
    import osqp
    from scipy import sparse

    P, g, A, b, C, lo, up = mpc.qp_matrices(*problems[0])
    M = sparse.csc_matrix(np.vstack([A, C]))
    solver = osqp.OSQP()
    solver.setup(sparse.csc_matrix(np.triu(P)), g, M, np.concatenate([b, lo]),
                 np.concatenate([b, up]), eps_rel=0.0, max_iter=20000, verbose=False,
                 warm_starting=True, **settings)
    times, du0, fails = [], [], 0
    for (u_past, y_past), r in zip(problems, ref):
        start = time.perf_counter()
        _, g, _, b, _, lo, up = mpc.qp_matrices(u_past, y_past)
        solver.update(q=g, l=np.concatenate([b, lo]), u=np.concatenate([b, up]))
        res = solver.solve(raise_error=False)
        u0 = mpc.first_input(res.x) if res.x is not None else np.nan
        times.append(time.perf_counter() - start)
        ok = res.info.status_val in (1, 2) and np.all(np.isfinite(u0))
        fails += not ok
        du0.append(_deviation(u0 if ok else np.nan, r))
    return times, du0, fails


def _cvxpy(mpc: Ddmpc, problems, ref):
    """Eq. (6)-(9) as written: variables h and sigma, parameters for the initial condition
    (one input)."""
    import cvxpy as cp

    cfg, n, L, p = mpc.config, mpc.n, mpc.L, mpc.p
    N = min(cfg.data_length, len(mpc.dataset.u))
    us = mpc.u_scale  # inputs normalised as in the QP
    Hu = hankel(mpc.dataset.u[-N:] / us, L + n)  # the data's Hankel matrices, no reduction
    Hy = hankel(mpc.dataset.y[-N:] / mpc.y_scale, L + n)
    h = cp.Variable(Hu.shape[1])
    sigma = cp.Variable((n + L) * p)
    u_init = cp.Parameter(n)
    y_init = cp.Parameter(n * p)
    u_bar = Hu @ h
    y_bar = Hy @ h - sigma  # normalised outputs
    q = np.tile(mpc._q_weights, L)
    y_s = np.tile(mpc.y_s, L)
    cost = (cfg.r_input * cp.sum_squares(u_bar[n:] - mpc.u_s[0] / us)
            + cfg.r_input_change * cp.sum_squares(u_bar[n:] - u_bar[n - 1:n + L - 1])
            + cp.sum_squares(cp.multiply(np.sqrt(q), y_bar[n * p:] - y_s))
            + cfg.lambda_h * mpc.eps_bar * cp.sum_squares(h)
            + cfg.lambda_sigma * cp.sum_squares(sigma))
    cons = [u_bar[:n] == u_init, y_bar[:n * p] == y_init,
            u_bar[L:L + n] == mpc.u_s[0] / us, y_bar[L * p:(L + n) * p] == np.tile(mpc.y_s, n),
            cp.abs(u_bar[n:]) <= cfg.u_max_rad / us,
            cp.abs(u_bar[n:] - u_bar[n - 1:n + L - 1]) <= cfg.du_max_rad / us]
    prob = cp.Problem(cp.Minimize(cost), cons)
    times, du0, fails = [], [], 0
    for (u_past, y_past), r in zip(problems, ref):
        start = time.perf_counter()
        u_init.value = np.asarray(u_past, dtype=float).ravel() / us
        y_init.value = (np.asarray(y_past) / mpc.y_scale).ravel()
        try:
            prob.solve(warm_start=True)
            u0 = float(u_bar.value[n]) * us if h.value is not None else np.nan
        except cp.error.SolverError:
            u0 = np.nan
        times.append(time.perf_counter() - start)
        fails += not np.isfinite(u0)
        du0.append(_deviation(u0, r))
    return times, du0, fails


def measure(dataset_path: str, sizes: list[tuple[int, int]], steps: int,
            solvers=("proxsuite", "daqp", "osqp", "cvxpy"), reference_every: int = 10,
            experiment: str | None = None, polished: bool = False) -> list[dict]:
    """Rows of per-step times; ``experiment``: the controller's settings from that file;
    ``polished``: OSQP (its row and the reference) at eps_abs 1e-5 and polished."""
    data = Dataset.load(resolve_config_path(dataset_path))
    qp_config, order, scales = _controller_of(experiment)
    if order:
        data = replace(data, order=order)
    m, p = data.u.shape[1], data.y.shape[1]
    # (position, velocity) per pair of outputs, as the servos scale them
    y_scale = np.array((list(scales) * p)[:p])
    rows = []
    for N, L in sizes:
        if N > len(data.u) - steps:
            e = f"N = {N} + {steps} steps needs more than the dataset's {len(data.u)} samples"
            print(f"{'-':>9} N={N:4d} L={L:3d}  not possible: {e}", flush=True)
            rows += [{"solver": s, "N": N, "L": L, "error": e} for s in solvers]
            continue
        # receding horizon (every step solves), no budget: time is what is measured
        cfg = replace(qp_config, horizon=L, data_length=N, steps_per_solve=1,
                      time_budget_s=10.0)
        def factory(solver="proxsuite"):
            return Ddmpc(data, replace(cfg, solver=solver), np.zeros(m), np.zeros(p), y_scale)

        try:
            mpc = factory()
        except DatasetError as e:  # e.g. N = 200 cannot be exciting of order L + 2n = 108
            print(f"{'-':>9} N={N:4d} L={L:3d}  not possible: {e}", flush=True)
            rows += [{"solver": s, "N": N, "L": L, "error": str(e)} for s in solvers]
            continue
        problems = _problems(data, data.order, steps)
        reference = _polished_reference_u0 if polished else _reference_u0
        ref = [reference(mpc, *pr) if k % reference_every == 0 else None
               for k, pr in enumerate(tqdm(problems, desc=f"reference N={N} L={L}",
                                           leave=False))]
        for solver in solvers:
            if solver in ("proxsuite", "daqp"):
                t, d, f = _ours(factory, problems, ref, solver)
            elif solver == "osqp":
                t, d, f = _osqp(mpc, problems, ref, OSQP_POLISHED if polished else OSQP_TIGHT)
            else:
                t, d, f = _cvxpy(mpc, problems[:max(20, steps // 5)], ref)
            rows.append(_stats(t[1:], d, solver, N, L, f, m, p))  # the first (cold) apart
            r = rows[-1]
            print(f"{solver:>9} m={m} p={p} N={N:4d} L={L:3d}  p50 {r['p50_ms']:8.3f} ms  p99 "
                  f"{r['p99_ms']:8.3f} ms  max {r['max_ms']:8.3f} ms  max|du0| "
                  f"{r['max_abs_du0']:.2e}  failures {r['failures']}", flush=True)
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", help="write the rows to this JSON file")
    parser.add_argument("--steps", type=COUNT, default=300, help="control steps per configuration")
    parser.add_argument("--case", choices=sorted(CASES), default="bottle",
                        help="bottle (m = 1, p = 2) or ball (m = 2, p = 4): the dataset, "
                             "sizes and solvers below default to the case's")
    parser.add_argument("--sizes", default=None,
                        help="NxL configurations (default: the case's; bottle: N 200/400/800 x "
                             "L 25/50/100, ball: 400x50)")
    parser.add_argument("--dataset", default=None, help="default: the case's")
    parser.add_argument("--reference-every", type=COUNT, default=10,
                        help="compare the first input with the tight reference on every k-th "
                             "step (default 10)")


def main(args: argparse.Namespace) -> int:
    dataset, default_sizes, solvers, experiment = CASES[args.case]
    sizes = [tuple(int(v) for v in s.split("x")) for s in (args.sizes or default_sizes).split(",")]
    rows = measure(args.dataset or dataset, sizes, args.steps, solvers,
                   reference_every=args.reference_every, experiment=experiment,
                   polished=args.case == "ball")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
        print(f"wrote {args.json}")
    return 0
