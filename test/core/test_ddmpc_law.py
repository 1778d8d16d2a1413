"""What a DDMPC has learned: its unconstrained law, its predictor, the closed loop's modes, and
how much of a dataset's input its collector explains."""
import math
from dataclasses import replace

import numpy as np
import pytest

from tactile_servo.core.bottle.dataset_quality import collector_share, dataset_quality
from tactile_servo.core.bottle.ddmpc import Dataset, Ddmpc, DdmpcConfig
from tactile_servo.core.bottle.ddmpc_law import (ArxModel, LinearLaw, closed_loop_modes, fit_arx,
                                                 predicted_response, unconstrained_law,
                                                 weight_sensitivity)
from tactile_servo.paths import resolve_config_path

RATE = 250.0


def random_plant(rng, n=3):
    A = rng.normal(size=(n, n))
    A *= 0.95 / max(abs(np.linalg.eigvals(A)))
    return A, rng.normal(size=(n, 1)), rng.normal(size=(2, n))


def simulate(plant, u, x0):
    """Outputs y_k with u_k the input in force before y_k (applied from instant k-1 on)."""
    A, B, C = plant
    x, ys = x0.copy(), []
    for uk in u:
        x = A @ x + B @ uk
        ys.append(C @ x)
    return np.array(ys)


def data(rng, N=160, eps=0.0):
    plant = random_plant(rng)
    u = rng.uniform(-0.02, 0.02, size=(N, 1))
    y = simulate(plant, u, np.zeros(3)) + rng.uniform(-eps, eps, size=(N, 2))
    return Dataset(u, y, RATE, 3, np.full(2, max(eps, 1e-4)), "test"), plant


LOOSE = dict(horizon=12, data_length=160, u_max_rad=1.5, du_max_rad=1.5, lambda_h=1e-3,
             lambda_sigma=1e4, enforce_time_budget=False)


def assert_law_is_the_qp(mpc, plant, rng, windows):
    """On random past windows from rest-like states, the law's input is the QP's first input."""
    law = unconstrained_law(mpc)
    states = plant[0].shape[0]
    for _ in range(windows):
        u_past = rng.uniform(-0.01, 0.01, size=(mpc.n, mpc.m))
        y_past = simulate(plant, u_past, rng.normal(size=states) * 0.01)
        mpc.reset()
        mpc.set_last_input(u_past[-1])
        step = mpc.step(u_past, y_past)
        assert step.ok
        assert law(u_past, y_past) == pytest.approx(step.u, abs=1e-9)


def test_the_law_is_the_qps_first_input_wherever_no_limit_binds_and_not_where_one_does():
    rng = np.random.default_rng(0)
    ds, plant = data(rng, eps=1e-3)
    mpc = Ddmpc(ds, DdmpcConfig(**LOOSE, r_input=0.5, r_input_change=2.0), [0.0], [0.0, 0.0],
                [0.01, 0.01])
    assert_law_is_the_qp(mpc, plant, rng, windows=5)
    tight = Ddmpc(ds, DdmpcConfig(**{**LOOSE, "du_max_rad": 1e-4}, r_input=0.5), [0.0],
                  [0.0, 0.0], [0.01, 0.01])
    u_past = np.zeros((3, 1))
    y_past = np.full((3, 2), 5.0)  # far from rest: the plan wants a large first change
    tight.set_last_input(u_past[-1])
    free = unconstrained_law(tight)(u_past, y_past)[0]
    bound = tight.step(u_past, y_past).u[0]
    assert abs(bound) == pytest.approx(1e-4) and abs(free) > 10 * abs(bound)


def test_the_law_is_the_qps_first_input_with_two_inputs():
    """Two inputs (the ball's case): both inputs' gains, the increment cost on each channel."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    plant = (A, rng.normal(size=(4, 2)), rng.normal(size=(4, 4)))
    u = rng.uniform(-0.02, 0.02, size=(220, 2))
    y = simulate(plant, u, np.zeros(4)) + rng.uniform(-1e-3, 1e-3, size=(220, 4))
    ds = Dataset(u, y, RATE, 2, np.full(4, 1e-3), "test")
    # lambda_h 1: with two inputs and lambda_h 1e-3 the QP is so ill-conditioned that DAQP
    # stops at its iteration limit
    mpc = Ddmpc(ds, DdmpcConfig(**{**LOOSE, "data_length": 220, "lambda_h": 1.0}, r_input=0.5,
                                r_input_change=2.0), [0.0, 0.0], [0.0] * 4, [0.01] * 4)
    assert (mpc.n, mpc.m, mpc.p) == (2, 2, 4)
    assert_law_is_the_qp(mpc, plant, rng, windows=3)


def test_a_laws_frequency_response_is_that_of_its_recursion():
    # u_t+1 = 0.6 u_t + 0.3 u_t-1 + 2 y_t - 1 y_t-1 (one output): B(z) / (z - A(z))
    law = LinearLaw(np.array([[0.3, 0.6]]), np.array([[-1.0, 2.0]]), np.zeros(1), RATE)
    assert (law.n, law.m, law.p) == (2, 1, 1)
    for f in (0.5, 3.0, 40.0):
        z = np.exp(2j * math.pi * f / RATE)
        expected = (2.0 - 1.0 / z) / (z - 0.6 - 0.3 / z)
        assert law.frequency_response(np.array([f]))[0, 0, 0] == pytest.approx(expected)
    band = law.band_gain(3.0, 8.0)
    grid = np.abs(law.frequency_response(np.linspace(3.0, 8.0, 41))[:, 0, 0])
    assert band[0, 0] == pytest.approx(np.sqrt(np.mean(grid ** 2)))


def test_noise_free_data_predict_the_plants_step_response():
    rng = np.random.default_rng(1)
    ds, plant = data(rng)
    mpc = Ddmpc(ds, DdmpcConfig(**LOOSE), [0.0], [0.0, 0.0], [0.01, 0.01])
    step = np.full((12, 1), 0.005)
    expected = simulate(plant, step, np.zeros(3))
    predicted = predicted_response(mpc, step)
    assert np.abs(predicted - expected).max() < 1e-4 * np.abs(expected).max()
    # the data from a different plant predict something else
    other, _ = data(np.random.default_rng(2))
    wrong = predicted_response(Ddmpc(other, DdmpcConfig(**LOOSE), [0.0], [0.0, 0.0],
                                     [0.01, 0.01]), step)
    assert np.abs(wrong - expected).max() > 0.1 * np.abs(expected).max()


def test_arx_fit_recovers_a_known_plant():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(400, 1))
    y = np.zeros((400, 1))
    for t in range(2, 400):  # y_t = 1.5 y_t-1 - 0.7 y_t-2 + 0.4 u_t + 0.2 u_t-1
        y[t] = 1.5 * y[t - 1] - 0.7 * y[t - 2] + 0.4 * u[t] + 0.2 * u[t - 1]
    arx = fit_arx(u, y, na=2, nb=2)
    assert arx.output_coefficients[:, 0, 0] == pytest.approx([1.5, -0.7], abs=1e-9)
    assert arx.input_coefficients[:, 0, 0] == pytest.approx([0.4, 0.2], abs=1e-9)
    assert arx.fit[0] == pytest.approx(1.0)


def double_integrator(b=0.01):
    # y_t = 2 y_t-1 - y_t-2 + b u_t-1 (u_t, in force before y_t, acts one sample later)
    return ArxModel(np.array([[[2.0]], [[-1.0]]]), np.array([[[0.0]], [[b]]]), np.zeros(1),
                    np.ones(1))


def pd_poles(b, kp, kd):
    # u_t = -kp y_t-1 - kd (y_t-1 - y_t-2): z^3 - 2 z^2 + (1 + b (kp + kd)) z - b kd = 0
    return np.roots([1.0, -2.0, 1.0 + b * (kp + kd), -b * kd])


def as_modes(poles):
    out = []
    for z in poles:
        s = np.log(complex(z)) * RATE
        if s.imag >= -1e-12:
            out.append((abs(s.imag) / (2 * math.pi), -s.real / abs(s)))
    return sorted(out, key=lambda m: m[1])


def test_closed_loop_modes_are_the_poles_of_plant_and_law():
    b, kp, kd = 0.01, 0.5, 4.0
    law = LinearLaw(np.zeros((1, 2)), np.array([[kd, -(kp + kd)]]), np.zeros(1), RATE)
    modes = closed_loop_modes(law, double_integrator(b))
    got = [(m.frequency_hz, m.damping) for m in modes]
    assert np.allclose(got, as_modes(pd_poles(b, kp, kd)), atol=1e-6)
    # a velocity channel through a FIR of the position's differences: taps [1] is the first
    # difference times the rate, so a velocity gain kd / rate is the same law
    law_fir = LinearLaw(np.zeros((1, 2)), np.array([[0.0, 0.0, -kp, -kd / RATE]]),
                        np.zeros(1), RATE)
    fir = closed_loop_modes(law_fir, double_integrator(b), velocity_taps=np.array([1.0]))
    assert np.allclose([(m.frequency_hz, m.damping) for m in fir], got, atol=1e-6)
    with pytest.raises(ValueError, match="velocity_taps"):
        closed_loop_modes(law_fir, double_integrator(b))


def test_weights_act_once_the_input_is_normalised():
    rng = np.random.default_rng(4)
    ds, _ = data(rng, eps=1e-3)
    # the same value of R on the input in rad (1/rad^2) and on the input normalised by 0.01 rad
    cfg = DdmpcConfig(**{**LOOSE, "lambda_h": 1.0}, r_input=1.0)
    raw = Ddmpc(ds, replace(cfg, input_scale_rad=1.0), [0.0], [0.0, 0.0], [0.01, 0.01])
    scaled = Ddmpc(ds, cfg, [0.0], [0.0, 0.0], [0.01, 0.01])
    raw_r, scaled_r = (weight_sensitivity(m)["r_input"]["law_change"] for m in (raw, scaled))
    assert scaled_r > 100 * raw_r
    assert weight_sensitivity(scaled)["r_input_change"] == {"off": True}


def test_the_collector_share_tells_open_loop_from_closed_loop_data():
    rng = np.random.default_rng(5)
    N = 400
    # closed loop: the input increments are an incremental PD of the outputs, plus a little
    y = np.zeros((N, 2))
    u = np.zeros((N, 1))
    for k in range(1, N - 1):
        y[k] = 0.95 * y[k - 1] + [0.02 * u[k, 0], 0.1 * u[k, 0]] + rng.normal(0, 0.01, 2)
        u[k + 1] = u[k] - 1.5 * (y[k, 0] - y[k - 1, 0]) - 0.5 * (y[k, 1] - y[k - 1, 1]) \
            + rng.normal(0, 0.001)
    closed, gains = collector_share(u, y)
    assert closed > 0.9
    assert gains[0] == pytest.approx([-1.5, -0.5, 0.0], abs=0.05)
    # open loop: white inputs the outputs never feed back into
    u_open = rng.normal(0, 0.02, size=(N, 1))
    y_open = np.cumsum(rng.normal(0, 0.01, size=(N, 2)), axis=0) + 0.1 * u_open
    assert collector_share(u_open, y_open)[0] < 0.1
    q = dataset_quality(u_open, y_open, order=3, horizon=20)
    assert q.input_hankel_rank == q.input_hankel_rank_needed == 26
    assert 0.0 < q.input_hankel_inverse_condition <= 1.0


def test_a_datasets_quality_is_saved_with_it_and_old_files_load_without(tmp_path):
    rng = np.random.default_rng(6)
    ds, _ = data(rng)
    ds.quality = {"collector_share": 0.25, "samples_judged": 160}
    ds.save(tmp_path / "d.npz")
    assert Dataset.load(tmp_path / "d.npz").quality == ds.quality
    np.savez(tmp_path / "old.npz", u=ds.u, y=ds.y, rate_hz=ds.rate_hz, order=ds.order,
             eps_bar=ds.eps_bar, source="old")  # a file made before the quality was recorded
    assert Dataset.load(tmp_path / "old.npz").quality == {}


# the designs were measured at the skin's default read-out (docs/ddmpc_data.md: s = 1), not at
# the bottle experiments' calibration point
SKIN_DEFAULTS = ["bottle_sim.sim.skin.readout.creep_fraction=0.375",
                 "bottle_sim.sim.skin.readout.row_gain_noise=0.3125"]


def test_the_open_loop_collection_leaves_the_collector_out_of_its_data(tmp_path):
    """The open-loop design's data: the collector's share of the input is near zero, the input
    persistently exciting; the paper's closed-loop collection's data are mostly the collector's
    law (its share is what the open-loop design is measured against)."""
    from tactile_servo.run import run

    m = run("experiments/bottle_ddmpc_collect_open_loop.yaml", tmp_path / "open",
            driver="in-process", figures=False, sets=SKIN_DEFAULTS)
    q = m["dataset"]["quality"]
    assert q["collector_share"] < 0.05
    assert q["input_hankel_rank"] == q["input_hankel_rank_needed"]
    assert Dataset.load(tmp_path / "open" / "dataset.npz").quality == q
    shipped = Dataset.load(resolve_config_path("datasets/bottle_ddmpc.npz"))
    assert shipped.quality["collector_share"] > 0.9


def test_ddmpc_law_reports_the_law_the_predictor_and_the_modes(tmp_path):
    """``tactile-servo ddmpc-law`` on the shipped bottle DDMPC: the law is the QP's (its gains
    reproduce the QP where no limit binds), the plant's step is measured, the modes found."""
    import json

    from tactile_servo.cli import main

    assert main(["ddmpc-law", "--plant-seeds", "2", "--run-duration", "3",
                 "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "law.json").read_text())
    assert (tmp_path / "law.png").stat().st_size > 10_000
    from tactile_servo.spec.experiment import load_experiment
    from tactile_servo.tools.ddmpc_law import controller_of

    _, servo = controller_of(load_experiment(resolve_config_path(
        "experiments/bottle_ddmpc.yaml")), [])
    law = unconstrained_law(servo.mpc)
    assert report["law"]["output_gains"] == law.output_gains.tolist()
    pred = np.array(report["predictor"]["predicted"])
    plant = np.array(report["predictor"]["plant_measured"])
    assert pred.shape == plant.shape == (50, 2) and np.all(np.isfinite(plant))
    # the plant's measured response to the step is small and not zero: paired runs differ
    assert 1e-5 < np.abs(plant[:, 0]).max() < 1e-3
    assert report["modes"]["least_damped"] and report["dataset"]["quality"]["collector_share"]


def test_a_truth_dataset_has_the_runs_inputs_and_noise_bound_and_the_contacts_true_outputs(
        tmp_path):
    """The diagnostic collection (outputs from the ground truth): the same inputs and eps_bar
    as the skin's dataset of the same run, outputs that are the contact's true position and
    velocity (they differ from the skin's by the read-out's error, and follow the truth)."""
    from tactile_servo.analysis.bottle import run_series
    from tactile_servo.run import run

    run("experiments/bottle_ddmpc_collect_open_loop.yaml", tmp_path / "skin",
        driver="in-process", sets=SKIN_DEFAULTS)
    run("experiments/bottle_ddmpc_collect_open_loop_truth.yaml", tmp_path / "truth",
        driver="in-process", sets=SKIN_DEFAULTS)
    skin = Dataset.load(tmp_path / "skin" / "dataset.npz")
    truth = Dataset.load(tmp_path / "truth" / "dataset.npz")
    assert np.array_equal(skin.u, truth.u) and np.array_equal(skin.eps_bar, truth.eps_bar)
    assert "ground truth" in truth.source and truth.order == 4
    assert np.std(truth.y[:, 0] - skin.y[:, 0]) > 1e-4
    series = run_series(tmp_path / "truth")
    # the true positions span what the series' truth spans over the window, not the skin's
    window = (series.t_truth >= 0.1) & (series.t_truth <= 1.1)
    assert truth.y[:, 0].min() + 0.13 == pytest.approx(series.c_true[window].min(), abs=2e-4)
