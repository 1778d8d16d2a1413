"""The DDMPC core: Lemma 1, persistency of excitation, the QP against an independent solver."""
import math
from dataclasses import replace

import numpy as np
import osqp
import pytest
from scipy import sparse

from tactile_servo.core.bottle.ddmpc import Dataset, DatasetError, Ddmpc, DdmpcConfig, StepStatus
from tactile_servo.core.bottle.hankel import hankel, persistency_rank


def random_lti(rng, n=3, m=1, p=2):
    A = rng.normal(size=(n, n))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    return A, rng.normal(size=(n, m)), rng.normal(size=(p, n)), rng.normal(size=(p, m))


def simulate(system, u, x0):
    A, B, C, D = system
    x, ys = x0.copy(), []
    for uk in u:
        ys.append(C @ x + D @ uk)
        x = A @ x + B @ uk
    return np.array(ys)


def test_hankel_layout():
    H = hankel(np.arange(6.0), 3)
    assert H.tolist() == [[0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 5]]
    assert hankel(np.arange(12.0).reshape(6, 2), 2).shape == (4, 5)


def test_lemma_1_data_spans_exactly_the_systems_trajectories():
    rng = np.random.default_rng(0)
    system = random_lti(rng)
    n, L, N = 3, 10, 80
    u = rng.normal(size=(N, 1))
    y = simulate(system, u, rng.normal(size=3))
    rank, needed = persistency_rank(u, L + n)
    assert rank == needed
    H = np.vstack([hankel(u, L), hankel(y, L)])
    u_new = rng.normal(size=(L, 1))
    y_new = simulate(system, u_new, rng.normal(size=3))  # another trajectory of the system
    target = np.concatenate([u_new.ravel(), y_new.ravel()])
    h, *_ = np.linalg.lstsq(H, target, rcond=None)
    assert np.abs(H @ h - target).max() < 1e-8
    y_wrong = y_new.copy()
    y_wrong[4, 0] += 0.1  # not a trajectory any more
    target = np.concatenate([u_new.ravel(), y_wrong.ravel()])
    h, *_ = np.linalg.lstsq(H, target, rcond=None)
    assert np.abs(H @ h - target).max() > 1e-3


def dataset(rng, N=120, n=3, eps=0.0):
    system = random_lti(rng, n=n)
    u = rng.uniform(-0.2, 0.2, size=(N, 1))
    y = simulate(system, u, np.zeros(n)) + rng.uniform(-eps, eps, size=(N, 2))
    return Dataset(u, y, 300.0, n, max(eps, 1e-3), "test"), system


def test_a_dataset_that_is_not_persistently_exciting_is_refused():
    rng = np.random.default_rng(1)
    data, _ = dataset(rng)
    data.u[:] = 0.1  # constant input: rank 1
    with pytest.raises(DatasetError, match="order L [+] 2n = 16: Hankel rank 1, needed 16"):
        Ddmpc(data, DdmpcConfig(horizon=10, data_length=120), [0.0], [0.0, 0.0])


SOLVED = {"proxsuite": "PROXQP_SOLVED", "daqp": "DAQP_SOLVED"}


@pytest.mark.parametrize("solver", sorted(SOLVED))
@pytest.mark.parametrize("seed", range(5))
def test_qp_solution_equals_osqp_on_random_instances(seed, solver):
    rng = np.random.default_rng(10 + seed)
    data, system = dataset(rng, eps=0.01)
    cfg = DdmpcConfig(horizon=10, data_length=120, du_max_rad=0.05, u_max_rad=0.2,
                      lambda_h=1.0, lambda_sigma=1e3, q_position=10.0, q_velocity=1.0,
                      eps_abs=1e-9, solver=solver)
    ctrl = Ddmpc(data, cfg, [0.0], [0.0, 0.0])
    u_past = rng.uniform(-0.1, 0.1, 3)
    y_past = simulate(system, u_past[:, None], rng.normal(size=3) * 0.1)
    h, status, _, _ = ctrl.solve(u_past, y_past)
    assert status == SOLVED[solver]
    P, g, A, b, C, lo, hi = ctrl.qp_matrices(u_past, y_past)
    solver = osqp.OSQP()
    solver.setup(sparse.csc_matrix(P), g, sparse.csc_matrix(np.vstack([A, C])),
                 np.concatenate([b, lo]), np.concatenate([b, hi]), eps_abs=1e-10,
                 eps_rel=1e-10, max_iter=200000, polishing=True, verbose=False)
    ref = solver.solve(raise_error=False)
    assert ref.info.status == "solved"
    u_ours, u_ref = ctrl.Hu @ h, ctrl.Hu @ ref.x
    assert np.abs(u_ours - u_ref).max() < 1e-5
    cost = lambda x: 0.5 * x @ P @ x + g @ x  # noqa: E731
    assert cost(h) == pytest.approx(cost(ref.x), rel=1e-6, abs=1e-9)


def test_steps_are_within_limits_and_fall_back_without_nan():
    rng = np.random.default_rng(3)
    data, system = dataset(rng, eps=0.01)
    cfg = DdmpcConfig(horizon=10, data_length=120, du_max_rad=0.02, u_max_rad=0.1,
                      steps_per_solve=3)
    ctrl = Ddmpc(data, cfg, [0.0], [0.0, 0.0])
    last = 0.0
    statuses = []
    for k in range(12):
        u_past = np.full(3, last)
        y_past = np.full((3, 2), 0.5 if k < 11 else np.nan)
        step = ctrl.step(u_past, y_past)
        u = float(step.u[0])
        assert np.isfinite(u) and abs(u) <= 0.1 + 1e-12
        assert abs(u - last) <= 0.02 + 1e-12
        last = u
        statuses.append(step.status)
    # a solve every 3rd step, its plan in between; step 11 would replay the plan of step 9,
    # but its input is NaN: that is caught first, never passed off as a planned input
    assert statuses[:11] == [StepStatus.SOLVED, StepStatus.PLAN, StepStatus.PLAN] * 3 + \
        [StepStatus.SOLVED, StepStatus.PLAN]
    assert statuses[11] is StepStatus.FALLBACK_BAD_INPUT and not step.ok
    assert math.isnan(step.max_abs_sigma) and math.isnan(step.slack_ratio)  # no plan: no slack


def test_a_planned_step_is_ok_and_the_slack_ratio_is_bound_10s():
    """Between solves the stored plan's inputs are valid steps (ok, status PLAN); at a solve
    the slack ratio is max|sigma| over eq. (10)'s eps_bar (1 + ||h||_1), from the solution."""
    rng = np.random.default_rng(3)
    data, _ = dataset(rng, eps=0.01)
    ctrl = Ddmpc(data, DdmpcConfig(horizon=10, data_length=120, steps_per_solve=2,
                                   enforce_time_budget=False), [0.0], [0.0, 0.0])
    u_past, y_past = np.zeros(3), np.full((3, 2), 0.5)
    h, *_ = ctrl.solve(u_past.reshape(3, 1), y_past)
    _, _, sigma = ctrl.predict(h, y_past)
    solved = ctrl.step(u_past, y_past)
    h_data = h if ctrl.basis is None else ctrl.basis @ h
    assert solved.status is StepStatus.SOLVED
    assert solved.max_abs_sigma == pytest.approx(np.abs(sigma).max(), rel=1e-9)
    assert solved.slack_ratio == pytest.approx(
        np.abs(sigma).max() / (ctrl.eps_bar * (1.0 + np.abs(h_data).sum())), rel=1e-9)
    planned = ctrl.step(np.full(3, solved.u[0]), y_past)
    assert planned.status is StepStatus.PLAN and planned.ok


def test_bench_reduced_qp_matches_the_full_formulation_in_cvxpy():
    """The row-space reduction of h (N = 400: 347 -> 162 variables) is exact: the first input
    equals that of eq. (6)-(9) written out in cvxpy with h and sigma as variables, and
    both equal the tight reference. Also the bench's own smoke test."""
    from tactile_servo.bench.ddmpc import measure

    rows = measure("datasets/bottle_ddmpc.npz", [(400, 25)], steps=12,
               solvers=("proxsuite", "osqp", "cvxpy"))
    by = {r["solver"]: r for r in rows}
    assert set(by) == {"proxsuite", "osqp", "cvxpy"}
    for r in rows:
        assert r["failures"] == 0 and r["max_abs_du0"] < 1e-5, r
        assert {"N", "L", "p50_ms", "p99_ms", "max_ms"} <= set(r)


@pytest.mark.parametrize("solver", sorted(SOLVED))
def test_solver_failure_and_time_budget_fall_back_to_the_last_plan(solver):
    rng = np.random.default_rng(4)
    data, system = dataset(rng, eps=0.01)
    base = dict(horizon=10, data_length=120, du_max_rad=0.02, u_max_rad=0.1, solver=solver)
    ctrl = Ddmpc(data, DdmpcConfig(**base, time_budget_s=0.003), [0.0], [0.0, 0.0])
    ticks = iter(np.arange(0.0, 100.0, 0.001))  # the solve's clock: each solve takes 1 ms
    ctrl.clock = lambda: next(ticks)
    u_past, y_past = np.zeros(3), np.full((3, 2), 0.3)
    first = ctrl.step(u_past, y_past)
    assert first.ok and first.status is StepStatus.SOLVED
    assert first.solver_status == SOLVED[solver]
    plan = first.planned_u[:, 0]
    ctrl.config = DdmpcConfig(**base, time_budget_s=5e-4)  # under the 1 ms a solve takes
    late = ctrl.step(np.full(3, first.u[0]), y_past)
    assert not late.ok and late.status is StepStatus.FALLBACK_OVER_TIME_BUDGET
    assert late.solver_status == SOLVED[solver]  # solved, but too late
    assert late.u[0] == pytest.approx(np.clip(plan[1], first.u[0] - 0.02, first.u[0] + 0.02))
    ctrl.config = DdmpcConfig(**base, time_budget_s=5e-4, enforce_time_budget=False)
    used = ctrl.step(np.full(3, late.u[0]), y_past)
    assert used.ok and used.status is StepStatus.SOLVED_OVER_TIME_BUDGET
    failing = Ddmpc(data, DdmpcConfig(**base, max_iter=1), [0.0], [0.0, 0.0])
    step = failing.step(u_past, y_past)
    assert not step.ok and step.status is StepStatus.FALLBACK_SOLVER_FAILED
    assert step.solver_status != SOLVED[solver] and np.all(np.isfinite(step.u))
    assert abs(step.u[0]) <= 0.02 + 1e-12  # no plan yet: towards u^s at the rate limit


def test_daqp_solves_the_same_qp_as_proxsuite():
    """The second solver on the same problems: the same first input (both to their
    tolerances), also with the input bounds active."""
    rng = np.random.default_rng(7)
    data, system = dataset(rng, eps=0.01)
    # the solvers' answers, not their speed: no fallback on a slow solve (a loaded machine)
    # inputs of 0.1 rad normalised to 1; a light input weight (10 per rad^2) lets the plans
    # reach the bounds
    base = dict(horizon=10, data_length=120, du_max_rad=0.02, u_max_rad=0.1,
                input_scale_rad=0.1, r_input=0.1, enforce_time_budget=False)
    prox = Ddmpc(data, DdmpcConfig(**base, solver="proxsuite"), [0.0], [0.0, 0.0])
    dq = Ddmpc(data, DdmpcConfig(**base, solver="daqp"), [0.0], [0.0, 0.0])
    u = np.zeros(3)
    active = 0
    for k in range(40):
        y = np.full((3, 2), 0.6 * np.sin(k / 5.0)) + rng.normal(0, 0.01, (3, 2))
        a, b = prox.step(u, y), dq.step(u, y)
        # solved, possibly over the time budget on a loaded machine (not enforced here)
        assert a.ok and b.ok and b.solver_status == "DAQP_SOLVED"
        assert b.status in (StepStatus.SOLVED, StepStatus.SOLVED_OVER_TIME_BUDGET)
        assert b.u[0] == pytest.approx(a.u[0], abs=1e-6)
        assert np.abs(b.planned_u - a.planned_u).max() < 1e-5
        active += np.isclose(np.abs(a.planned_u), 0.1).any()
        u = np.r_[u[1:], a.u[0]]
    assert active > 0  # some plans rest on the input bound


def test_daqp_runs_are_reproducible_from_process_to_process():
    """The bottle with the DDMPC on DAQP, 2 s in process, in three fresh processes: the same
    commands to the last bit. (With proxsuite's AVX2 build the same run came out in two
    rounding variants, 4 and 2 of 6 processes, 2026-12-13: docs/measurements.md.)"""
    import subprocess
    import sys

    code = ("import hashlib\n"
            "from tactile_servo.run.in_process import run_bottle_loop\n"
            "from tactile_servo.run.graph import run_overrides\n"
            "from tactile_servo.spec.experiment import load_experiment\n"
            "exp = load_experiment('config/experiments/bottle_ddmpc.yaml')\n"
            "sets = ['ddmpc_controller.controller.ddmpc.solver=daqp']\n"
            "ov = run_overrides(exp, seed=2, duration_s=2.0, realtime=False, sets=sets,"
            " bag=None)\n"
            "series, _ = run_bottle_loop(exp, ov, 2.0)\n"
            "print(hashlib.sha256(series.alpha.tobytes()).hexdigest())\n")
    digests = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              check=True).stdout for _ in range(3)}
    assert len(digests) == 1, digests


def two_input_dataset(rng, N=300, n=4, eps=0.005):
    """A random stable system with m = 2 inputs and p = 4 outputs (the ball's shape)."""
    system = random_lti(rng, n=n, m=2, p=4)
    u = rng.uniform(-0.2, 0.2, size=(N, 2))
    y = simulate(system, u, np.zeros(n)) + rng.uniform(-eps, eps, size=(N, 4))
    return Dataset(u, y, 250.0, n, eps, "test m=2"), system


@pytest.mark.parametrize("solver", sorted(SOLVED))
def test_two_inputs_solve_the_same_qp_as_osqp_and_keep_each_channel_in_its_limits(solver):
    """m = 2: the stacked Hankel rows, per-channel box and rate limits and the terminal input
    constraint, against OSQP on the same matrices; then a closed loop on the system itself."""
    rng = np.random.default_rng(21)
    data, system = two_input_dataset(rng)
    cfg = DdmpcConfig(horizon=12, data_length=300, du_max_rad=0.03, u_max_rad=0.15,
                      lambda_h=1.0, lambda_sigma=1e3, eps_abs=1e-9, solver=solver,
                      enforce_time_budget=False)
    ctrl = Ddmpc(data, cfg, [0.0, 0.0], np.zeros(4))
    assert ctrl.m == 2 and ctrl.A.shape[0] == 2 * 2 * 4 and ctrl.C.shape[0] == 2 * 2 * 12
    u_past = rng.uniform(-0.1, 0.1, (4, 2))
    y_past = simulate(system, u_past, rng.normal(size=4) * 0.3)
    h, status, _, _ = ctrl.solve(u_past, y_past)
    assert status == SOLVED[solver]
    P, g, A, b, C, lo, hi = ctrl.qp_matrices(u_past, y_past)
    ref_solver = osqp.OSQP()
    ref_solver.setup(sparse.csc_matrix(P), g, sparse.csc_matrix(np.vstack([A, C])),
                     np.concatenate([b, lo]), np.concatenate([b, hi]), eps_abs=1e-10,
                     eps_rel=1e-10, max_iter=200000, polishing=True, verbose=False)
    ref = ref_solver.solve(raise_error=False)
    assert ref.info.status == "solved"
    assert np.abs(ctrl.Hu @ h - ctrl.Hu @ ref.x).max() < 1e-5
    planned, _, _ = ctrl.predict(h, y_past)
    assert planned.shape == (12, 2)
    assert np.abs(planned[-4:]).max() < 1e-6  # terminal constraint (9): u = u^s = 0
    # closed loop from a disturbed state: bounded, rate-limited, back towards y^s = 0 faster
    # than the plant left alone (it is stable, slowest mode 0.9: u = 0 also decays, so the
    # comparison is with that open-loop response from the same state)
    A_, B_, C_, D_ = system
    x0 = rng.normal(size=4) * 0.5

    def outputs(control: bool) -> np.ndarray:
        x, ys, us, last = x0.copy(), [], [np.zeros(2)] * 4, np.zeros(2)
        for _ in range(4):
            ys.append(C_ @ x)
            x = A_ @ x
        for _ in range(60):
            u = np.zeros(2)
            if control:
                step = ctrl.step(np.array(us[-4:]), np.array(ys[-4:]))
                assert step.u.shape == (2,) and np.all(np.isfinite(step.u))
                assert np.all(np.abs(step.u) <= 0.15 + 1e-12)
                assert np.all(np.abs(step.u - last) <= 0.03 + 1e-12)
                u = last = step.u
            ys.append(C_ @ x + D_ @ u)
            x = A_ @ x + B_ @ u
            us.append(u)
        return np.array(ys[4:])

    closed, alone = outputs(True), outputs(False)
    # measured: output energy 32.1 against 42.3, final |y| 4e-4 against 6e-3
    assert np.sum(closed**2) < 0.8 * np.sum(alone**2)
    assert np.linalg.norm(closed[-1]) < 0.1 * np.linalg.norm(alone[-1])


def test_two_inputs_fall_back_per_channel_towards_the_equilibrium():
    rng = np.random.default_rng(22)
    data, _ = two_input_dataset(rng)
    cfg = DdmpcConfig(horizon=12, data_length=300, du_max_rad=0.02, u_max_rad=0.15)
    ctrl = Ddmpc(data, cfg, [0.05, -0.05], np.zeros(4))
    ctrl.set_last_input([0.0, 0.0])
    step = ctrl.step(np.zeros((4, 2)), np.full((4, 4), np.nan))
    assert step.status is StepStatus.FALLBACK_BAD_INPUT
    assert step.u.tolist() == pytest.approx([0.02, -0.02])  # each at its rate limit


@pytest.mark.parametrize("y_s, r_change", [((0.0, 0.0), 4.0), ((0.02, -0.01), 0.5)])
def test_the_normalised_cost_with_the_input_change_is_eq_6_in_radians(y_s, r_change):
    """The QP on the normalised input, with the increment cost, against eq. (6)-(9) written
    out in cvxpy in radians: R and the increment weight divided by the scale squared, the box
    and rate limits as they are. Both give the same first input, also about a set point away
    from zero."""
    import cvxpy as cp

    rng = np.random.default_rng(21)
    data, system = dataset(rng, eps=0.01)
    scale = 0.05
    cfg = DdmpcConfig(horizon=10, data_length=120, du_max_rad=0.03, u_max_rad=0.15,
                      input_scale_rad=scale, r_input=0.3, r_input_change=r_change, lambda_h=2.0,
                      lambda_sigma=300.0, q_position=1.0, q_velocity=0.2, eps_abs=1e-10,
                      enforce_time_budget=False)
    y_scale = np.array([0.5, 0.5])
    ctrl = Ddmpc(data, cfg, [0.01], list(y_s), y_scale)
    n, L = 3, 10
    y_s_bar = np.tile(np.asarray(y_s) / y_scale, L)  # y^s over the horizon, normalised
    Hu = hankel(data.u, L + n)
    Hy = hankel(data.y / y_scale, L + n)
    h = cp.Variable(Hu.shape[1])
    sigma = cp.Variable((n + L) * 2)
    u_bar, y_bar = Hu @ h, Hy @ h - sigma
    u_past = rng.uniform(-0.05, 0.05, 3)
    y_past = simulate(system, u_past[:, None], rng.normal(size=3) * 0.1)
    q = np.tile([1.0, 0.2], L)
    cost = (cfg.r_input / scale ** 2 * cp.sum_squares(u_bar[n:] - 0.01)
            + cfg.r_input_change / scale ** 2 * cp.sum_squares(u_bar[n:] - u_bar[n - 1:n + L - 1])
            + cp.sum_squares(cp.multiply(np.sqrt(q), y_bar[n * 2:] - y_s_bar))
            + cfg.lambda_h * ctrl.eps_bar * cp.sum_squares(h)
            + cfg.lambda_sigma * cp.sum_squares(sigma))
    cons = [u_bar[:n] == u_past, y_bar[:n * 2] == (y_past / y_scale).ravel(),
            u_bar[L:L + n] == 0.01, y_bar[L * 2:] == y_s_bar[:n * 2], cp.abs(u_bar[n:]) <= 0.15,
            cp.abs(u_bar[n:] - u_bar[n - 1:n + L - 1]) <= 0.03]
    cp.Problem(cp.Minimize(cost), cons).solve(solver=cp.CLARABEL)
    ctrl.set_last_input(u_past[-1:])
    step = ctrl.step(u_past, y_past)
    assert step.ok
    assert step.u[0] == pytest.approx(float(u_bar.value[n]), abs=1e-6)
    # the increment cost does act: without it the first input differs
    free = Ddmpc(data, replace(cfg, r_input_change=0.0), [0.01], list(y_s), y_scale)
    free.set_last_input(u_past[-1:])
    assert abs(free.step(u_past, y_past).u[0] - step.u[0]) > 1e-4


def test_the_fallback_goes_from_the_last_input_towards_the_equilibrium_at_the_rate_limit():
    rng = np.random.default_rng(22)
    data, _ = two_input_dataset(rng)
    cfg = DdmpcConfig(horizon=12, data_length=300, du_max_rad=0.02, u_max_rad=0.15)
    ctrl = Ddmpc(data, cfg, [0.05, -0.05], np.zeros(4))
    ctrl.set_last_input([0.04, 0.01])  # 10 mrad short of u^s on one, 60 mrad on the other
    step = ctrl.step(np.zeros((4, 2)), np.full((4, 4), np.nan))
    assert step.status is StepStatus.FALLBACK_BAD_INPUT
    assert step.u.tolist() == pytest.approx([0.05, -0.01])  # there; one rate step nearer


def test_the_predicted_future_slack_minimises_its_share_of_the_cost():
    """eq. (6)'s slack beyond the past window, for the plan found: each entry minimises
    q (y - y^s - sigma)^2 + lambda_sigma sigma^2, so q (sigma - free) + lambda sigma = 0 (free:
    the predicted output's distance from y^s), and the prediction is y - sigma."""
    rng = np.random.default_rng(4)
    data, _ = dataset(rng, eps=0.01)
    ctrl = Ddmpc(data, DdmpcConfig(horizon=10, data_length=120, lambda_sigma=30.0,
                                   q_position=10.0, q_velocity=1.0,
                                   enforce_time_budget=False), [0.0], [0.0, 0.0],
                 y_scale=[2.0, 0.5])  # sigma normalised, the prediction in the outputs' units
    u_past, y_past = np.zeros((3, 1)), np.full((3, 2), 0.3)
    h, *_ = ctrl.solve(u_past, y_past)
    _, predicted, sigma = ctrl.predict(h, y_past)
    n, L = ctrl.n, ctrl.L
    yh = (ctrl.Hy @ h).reshape(n + L, 2)
    free = yh[n:L] - ctrl.y_s
    q = ctrl._q_weights
    assert np.abs(free).max() > 1e-3  # a plan still on its way: the slack has work to do
    assert np.abs(q * (sigma[n:L] - free) + 30.0 * sigma[n:L]).max() < 1e-12
    # over the past window the slack is what eq. (8) asks: the model's past is the measured one
    assert (yh - sigma)[:n] * [2.0, 0.5] == pytest.approx(y_past, abs=1e-12)
    assert predicted == pytest.approx((yh - sigma)[n:] * [2.0, 0.5], abs=1e-15)


def test_a_zero_output_scale_and_a_pickled_dataset_are_refused(tmp_path):
    from tactile_servo.core.config import ConfigError

    rng = np.random.default_rng(1)
    data, _ = dataset(rng)
    with pytest.raises(ConfigError, match="y_scale"):
        Ddmpc(data, DdmpcConfig(horizon=10, data_length=120), [0.0], [0.0, 0.0],
              y_scale=[1.0, 0.0])
    path = tmp_path / "pickled.npz"
    np.savez(path, u=data.u.astype(object), y=data.y, rate_hz=300.0, order=3,
             eps_bar=data.eps_bar, source="x")
    with pytest.raises(DatasetError, match="cannot read dataset"):
        Dataset.load(path)  # object arrays would run code from the file: never loaded
