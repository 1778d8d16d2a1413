"""The DDMPC servo, its excitation, the PID servo and the dataset cut: no ROS, no simulator.

The plant of these tests is a linear stand-in of the bottle (150 Hz): a rolling double integrator
``c'' = k alpha_actual`` behind a first-order drive lag, so the closed loop is checked against
a system the data describe exactly (up to the added noise).
"""
import math

import numpy as np
import pytest

from tactile_servo.analysis.ddmpc_dataset import (DatasetSpec, estimate_noise_bound,
                                                  pairs_from_series)
from tactile_servo.core.bottle.ddmpc import Dataset, DatasetError, DdmpcConfig
from tactile_servo.core.bottle.ddmpc_servo import (DdmpcServo, DdmpcServoConfig, OnlineDataConfig,
                                                   input_excitation)
from tactile_servo.core.bottle.excitation import ExcitationConfig, PrbsExcitation
from tactile_servo.core.bottle.features import TactileFeatures
from tactile_servo.core.bottle.pid import PidConfig, PidServo, PidServoConfig
from tactile_servo.core.bottle.servo import FeatureSample

RATE = 150.0
REF = 0.13


def sample(in_contact, c, v, t=0.0, dt=1.0 / RATE):
    return FeatureSample(TactileFeatures(t, in_contact, c, 0.0, v), dt)


class LinearBottle:
    """x = (c - c_ref, c_dot, alpha_actual); u = commanded alpha; y = (c - c_ref, c_dot).
    Positive alpha (wrist up) rolls the bottle towards the elbow: ``c'' = -k alpha``."""

    def __init__(self, gain=6.54, lag_s=0.03, x0=(0.0, 0.0, 0.0), forcing_m_s2=0.0):
        dt = 1.0 / RATE
        self.forcing = np.array([0.5 * forcing_m_s2 * dt ** 2, forcing_m_s2 * dt, 0.0])
        a = dt / lag_s
        self.A = np.array([[1, dt, -0.5 * gain * dt ** 2], [0, 1, -gain * dt], [0, 0, 1 - a]])
        self.B = np.array([0, 0, a])
        self.x = np.array(x0, dtype=float)

    def output(self):
        return self.x[:2].copy()

    def step(self, u):
        self.x = self.A @ self.x + self.B * u + self.forcing


def collect(rng, samples=400, noise=(5e-5, 2e-4), gain=6.54):
    """PD-stabilised excitation data, in the Dataset convention (u before y)."""
    plant = LinearBottle(gain)
    u_prev, us, ys = 0.0, [], []
    for _ in range(samples):
        y = plant.output() + rng.normal(0, noise)
        us.append(u_prev)
        ys.append(y)
        u = float(np.clip(4.0 * y[0] + 0.6 * y[1] + rng.uniform(-0.01, 0.01), -0.25, 0.25))
        plant.step(u)
        u_prev = u
    return Dataset(np.array(us)[:, None], np.array(ys), RATE, 4, estimate_noise_bound(ys),
                   "linear stand-in")


def servo_config(**online):
    return DdmpcServoConfig(reference_m=REF, sample_every=1,
                            ddmpc=DdmpcConfig(time_budget_s=1.0),
                            online=OnlineDataConfig(**online))


def run_servo(servo, plant, samples, rng, noise=(5e-5, 2e-4)):
    alphas, ys = [], []
    for _ in range(samples):
        y = plant.output() + rng.normal(0, noise)
        out = servo.update(sample(True, y[0] + REF, y[1]))
        plant.step(out.alpha)
        alphas.append(out.alpha)
        ys.append(plant.output())
    return np.array(alphas), np.array(ys)


def test_the_servo_brings_the_linear_bottle_back_from_an_offset():
    rng = np.random.default_rng(1)
    servo = DdmpcServo(collect(rng), servo_config())
    plant = LinearBottle(x0=(0.01, 0.0, 0.0))  # 10 mm off
    alphas, ys = run_servo(servo, plant, 450, rng)  # 3 s
    assert np.all(np.isfinite(alphas)) and np.all(np.abs(alphas) <= 0.25 + 1e-12)
    assert np.all(np.abs(np.diff(alphas)) <= servo.config.ddmpc.du_max_rad + 1e-12)
    assert abs(ys[-1, 0]) < 1e-3 and abs(ys[-1, 1]) < 5e-3, ys[-1]
    assert np.abs(ys[-150:, 0]).max() < 1.5e-3  # stays there over the last second


def test_under_a_persistent_forcing_only_the_incremental_form_leaves_no_steady_error():
    """A constant acceleration along the forearm (what a moving forearm exerts): the paper's
    form ends every plan at u^s = 0 and settles off the reference; the incremental form holds
    the tilt that cancels the forcing (0.2 m/s^2 / 6.54 m/s^2 per rad = 0.031 rad). Both with
    the same weights (the incremental form wants a lighter lambda_h than the default: 1000
    shrinks its predictions towards zero, and with this noise it drifted)."""
    finals = {}
    for form in ("absolute", "incremental"):
        rng = np.random.default_rng(4)
        cfg = servo_config()
        cfg.input_form = form
        cfg.ddmpc.lambda_h, cfg.ddmpc.q_velocity = 100.0, 1.0
        servo = DdmpcServo(collect(rng), cfg)
        plant = LinearBottle(x0=(0.005, 0.0, 0.0), forcing_m_s2=0.2)
        alphas, ys = run_servo(servo, plant, 900, rng)  # 6 s
        assert np.all(np.abs(alphas) <= 0.25 + 1e-12)
        assert np.all(np.abs(np.diff(alphas)) <= cfg.ddmpc.du_max_rad + 1e-12)
        finals[form] = np.abs(ys[-150:, 0]).mean()
        assert alphas[-1] == pytest.approx(0.2 / 6.54, rel=0.05)
    assert finals["absolute"] > 2e-3  # a steady error of millimetres
    assert finals["incremental"] < 0.1e-3, finals


def test_under_a_persistent_forcing_the_moving_equilibrium_leaves_no_steady_error():
    """The absolute form with u^s moved by the integral of the position error (the form the
    bottle can use: the incremental one drifts there): the same forcing, the same weights, no
    steady error; u^s settles where the regularised plan needs it (not the physical 0.031
    rad: lambda_h shrinks h, the equilibrium input makes up for it)."""
    rng = np.random.default_rng(4)
    cfg = servo_config()
    cfg.ddmpc.lambda_h, cfg.ddmpc.q_velocity = 100.0, 1.0
    cfg.equilibrium_gain, cfg.equilibrium_limit_rad = 30.0, 0.2
    servo = DdmpcServo(collect(rng), cfg)
    plant = LinearBottle(x0=(0.005, 0.0, 0.0), forcing_m_s2=0.2)
    alphas, ys = run_servo(servo, plant, 900, rng)  # 6 s
    assert np.all(np.abs(np.diff(alphas)) <= cfg.ddmpc.du_max_rad + 1e-12)
    assert np.abs(ys[-150:, 0]).mean() < 0.1e-3
    assert alphas[-1] == pytest.approx(0.2 / 6.54, rel=0.05)
    assert 0.0 < servo.u_s[0] < cfg.equilibrium_limit_rad
    servo.reset()
    assert servo.u_s[0] == cfg.alpha_rest_rad and servo.mpc.u_s[0] == cfg.alpha_rest_rad


def test_without_feedback_the_same_plant_runs_away():
    """The check above can fail: the stand-in is unstable when alpha is held at 0."""
    plant = LinearBottle(x0=(0.01, 0.001, 0.0))
    for _ in range(450):
        plant.step(0.0)
    assert abs(plant.output()[0]) > 0.01


def test_sample_every_holds_the_input_between_control_instants():
    rng = np.random.default_rng(2)
    cfg = servo_config()
    cfg.sample_every = 3
    servo = DdmpcServo(collect(rng), cfg)
    # features at 3 x the data's rate: the control runs at the data's
    outs = [servo.update(sample(True, REF + 0.005, 0.01, dt=1.0 / (3 * RATE)))
            for _ in range(30)]
    assert [o.sampled for o in outs[:6]] == [True, False, False, True, False, False]
    for k, o in enumerate(outs):
        if not o.sampled:
            assert o.alpha == outs[k - k % 3].alpha and o.step is None


def test_data_sampled_at_another_rate_than_the_control_are_refused():
    cfg = servo_config()
    cfg.sample_every = 2  # features at RATE: the control would run at RATE / 2
    servo = DdmpcServo(collect(np.random.default_rng(2)), cfg)
    servo.update(sample(True, REF, 0.0))
    with pytest.raises(DatasetError, match="sample_every = 2.*150.0 Hz"):
        servo.update(sample(True, REF, 0.0))


def test_the_order_parameter_replaces_the_datasets():
    data = collect(np.random.default_rng(2))
    cfg = servo_config()
    cfg.order = 6
    servo = DdmpcServo(data, cfg)
    assert servo.n == servo.mpc.n == 6 and data.order == 4
    outs = [servo.update(sample(True, REF + 0.005, 0.01)) for _ in range(7)]
    # the past window is n = 6 samples long before the first solve
    assert [o.step is not None for o in outs] == [False] * 5 + [True] * 2


def test_lost_contact_and_nan_clear_the_history_and_return_to_rest_at_the_rate_limit():
    rng = np.random.default_rng(3)
    servo = DdmpcServo(collect(rng), servo_config())
    for _ in range(20):
        out = servo.update(sample(True, REF + 0.01, 0.02))
    assert out.step is not None and out.alpha != 0.0
    start = out.alpha
    du = servo.config.ddmpc.du_max_rad
    lost = [servo.update(sample(False, math.nan, math.nan)) for _ in range(3)]
    assert all(o.step is None and math.isfinite(o.alpha) for o in lost)
    assert lost[0].alpha == pytest.approx(start - math.copysign(min(du, abs(start)), start))
    nan = servo.update(sample(True, math.nan, 0.0))
    assert nan.step is None and math.isfinite(nan.alpha)
    # n = 4 new samples before the controller solves again
    back = [servo.update(sample(True, REF, 0.0)) for _ in range(4)]
    assert [o.step is not None for o in back] == [False, False, False, True]


def test_after_a_lost_contact_the_first_input_is_solved_afresh_not_a_stale_plan():
    """Multi-step scheme (a solve every 3rd instant): a contact lost while a plan is queued
    drops the plan; once the history refills, the first input comes from a new solve."""
    from tactile_servo.core.bottle.ddmpc import StepStatus

    rng = np.random.default_rng(5)
    cfg = servo_config()
    cfg.ddmpc.steps_per_solve = 3
    servo = DdmpcServo(collect(rng), cfg)
    outs = [servo.update(sample(True, REF + 0.01, 0.02)) for _ in range(5)]
    # history n = 4: the 4th sample solves, the 5th takes the plan's second input
    assert [o.step.status for o in outs[3:]] == [StepStatus.SOLVED, StepStatus.PLAN]
    servo.update(sample(False, math.nan, math.nan))  # lost with one planned input queued
    back = [servo.update(sample(True, REF, 0.0)) for _ in range(4)]
    assert back[3].step is not None and back[3].step.status is StepStatus.SOLVED


def test_reset_returns_the_servos_to_their_initial_state():
    rng = np.random.default_rng(6)
    data = collect(rng)
    servo = DdmpcServo(data, servo_config())
    first = [servo.update(sample(True, REF + 0.01, 0.02)).alpha for _ in range(8)]
    servo.update(sample(False, math.nan, math.nan))
    servo.reset()
    assert servo.alpha == servo.config.alpha_rest_rad and servo.swaps == 0
    again = [servo.update(sample(True, REF + 0.01, 0.02)).alpha for _ in range(8)]
    assert again == pytest.approx(first, abs=1e-9)  # the warm start may differ in the last digits
    pid = PidServo(PidConfig(kp=4.0, kd=0.6, ki=3.0), PidServoConfig(),
                   ExcitationConfig(amplitude_rad=0.005, hold_s=0.05, seed=1))
    run = lambda: [pid.update(sample(True, REF + 0.003 * k, 0.01, k / 300)).alpha  # noqa: E731
                   for k in range(40)]
    a = run()
    pid.reset()
    assert run() == a


def test_online_data_window_swaps_in_when_exciting_and_not_otherwise():
    rng = np.random.default_rng(4)
    data = collect(rng, gain=6.54)
    dither = ExcitationConfig(amplitude_rad=0.003, hold_s=0.02, rate_limit_rad_s=3.0, seed=1)
    heavier = dict(gain=4.0)  # a different bottle: the data no longer describe it
    servo = DdmpcServo(data, servo_config(enabled=True, period_s=1.0, min_excitation=0.02,
                                          dither=dither))
    alphas, ys = run_servo(servo, LinearBottle(**heavier, x0=(0.005, 0, 0)), 900, rng)
    assert servo.swaps >= 3 and np.all(np.isfinite(alphas))
    assert np.abs(ys[-150:, 0]).max() < 5e-3  # the dither moves it, the loop holds it
    strict = DdmpcServo(data, servo_config(enabled=True, period_s=1.0, min_excitation=100.0,
                                           dither=dither))
    run_servo(strict, LinearBottle(**heavier), 450, rng)
    assert strict.swaps == 0


def test_input_excitation_is_zero_for_a_constant_input():
    assert input_excitation(np.ones((100, 1)), 10) == pytest.approx(0.0, abs=1e-9)
    assert input_excitation(np.random.default_rng(0).normal(size=(100, 1)), 10) > 0.1


def test_prbs_is_seeded_bounded_and_rate_limited():
    cfg = ExcitationConfig(amplitude_rad=0.005, hold_s=0.2, rate_limit_rad_s=0.6, seed=7)
    t = np.arange(0, 5, 1 / 300)
    one, two = PrbsExcitation(cfg), PrbsExcitation(cfg)
    a = np.array([one.value(x) for x in t])
    assert np.array_equal(a, [two.value(x) for x in t])
    assert np.abs(a).max() <= 0.005 + 1e-15
    assert np.abs(np.diff(a)).max() <= 0.6 / 300 + 1e-12
    assert (a > 0.004).any() and (a < -0.004).any()
    assert PrbsExcitation(ExcitationConfig()).value(1.0) == 0.0  # amplitude 0: off


def test_pid_servo_at_half_rate_holds_and_excitation_does_not_enter_the_pid():
    pid = PidConfig(kp=4.0, kd=0.6, ki=0.0)
    plain = PidServo(pid, PidServoConfig(sample_every=2))
    excited = PidServo(pid, PidServoConfig(sample_every=2),
                       ExcitationConfig(amplitude_rad=0.005, hold_s=0.05, seed=1))
    outs_plain, outs_excited = [], []
    for k in range(60):
        c = REF + 0.002 * math.sin(k / 10)
        outs_plain.append(plain.update(sample(True, c, 0.0, k / 300)).alpha)
        outs_excited.append(excited.update(sample(True, c, 0.0, k / 300)).alpha)
    assert all(outs_plain[k] == outs_plain[k - 1] for k in range(1, 60, 2))
    assert excited.pid.alpha == plain.pid.alpha  # the PID's own state is the same
    assert outs_excited != outs_plain


def test_pairs_pair_each_output_with_the_input_before_it_in_the_controllers_phase():
    stamps = np.arange(20) / 300
    position = REF + np.arange(20) * 1e-3
    velocity = np.arange(20) * 1e-2
    # a controller at half rate acting at frames 1, 3, 5, ...: its command changes there
    command = np.concatenate([[0.0], np.repeat(np.arange(1, 11) * 0.1, 2)[:19]])
    u, y, t = pairs_from_series(stamps, position, velocity, np.ones(20, bool), command,
                                DatasetSpec(sample_every=2, reference_m=REF))
    assert np.allclose(t, stamps[3::2])  # phase 1, from the second instant on
    assert np.allclose(y[:, 0], np.arange(3, 20, 2) * 1e-3)
    assert np.allclose(u[:, 0], command[1:18:2])  # the command set at the instant before
    contact = np.ones(20, bool)
    contact[9] = False
    with pytest.raises(DatasetError, match="not in contact at 1 control"):
        pairs_from_series(stamps, position, velocity, contact, command,
                          DatasetSpec(sample_every=2, reference_m=REF))


def test_noise_bound_of_white_noise_is_three_sigma():
    rng = np.random.default_rng(5)
    y = np.stack([np.linspace(0, 0.01, 5000) + rng.normal(0, 1e-4, 5000),
                  rng.normal(0, 1e-3, 5000)], axis=1)
    assert estimate_noise_bound(y) == pytest.approx([3e-4, 3e-3], rel=0.05)


def test_a_dataset_with_nan_or_unreadable_is_refused_naming_the_problem(tmp_path):
    with pytest.raises(DatasetError, match="'y'"):
        Dataset(np.zeros((10, 1)), np.full((10, 2), np.nan), RATE, 4, [1e-4, 1e-4])
    bad = tmp_path / "bad.npz"
    np.savez(bad, u=np.zeros(3))
    with pytest.raises(DatasetError, match="cannot read dataset"):
        Dataset.load(bad)


def test_the_shipped_dataset_fits_the_shipped_controller():
    from tactile_servo.paths import resolve_config_path
    from tactile_servo.spec.experiment import load_experiment

    exp = load_experiment(resolve_config_path("experiments/bottle_ddmpc.yaml"))
    cfg = exp.config("ddmpc_controller", DdmpcServoConfig, "controller.")
    data = Dataset.load(resolve_config_path(exp.params["ddmpc_controller"]["dataset_file"]))
    servo = DdmpcServo(data, cfg)  # refuses data that is not persistently exciting
    frame_rate_hz = exp.param("bottle_sim.sim.skin.scan.frame_rate_hz")
    assert data.rate_hz == pytest.approx(frame_rate_hz / cfg.sample_every, rel=1e-3)
    assert data.y.shape[1] == 2 and data.order >= 1
    assert "from the Hankel singular values" in data.source  # n chosen from the data
    # collected through the graph (a bag), named by its experiment, not by a machine's folder
    assert np.all(data.eps_bar > 0)
    assert data.source.startswith("graph run of bottle_ddmpc_collect")
    assert servo.mpc.cols == cfg.ddmpc.data_length - (cfg.ddmpc.horizon + data.order) + 1


def run_with_solver_faults(**faults):
    """The linear stand-in under the servo for 0.5 s, with solver faults forced; per control
    instant (stamp, step, alpha, fallback)."""
    from tactile_servo.core.bottle.ddmpc_servo import SolverFaultConfig

    rng = np.random.default_rng(3)
    config = servo_config()
    config.solver_faults = SolverFaultConfig(**faults)
    servo = DdmpcServo(collect(rng), config)
    plant = LinearBottle(x0=(0.005, 0.0, 0.0))
    rows = []
    for k in range(75):
        t = k / RATE
        y = plant.output()
        features = TactileFeatures(t, True, y[0] + REF, 0.0, y[1])
        out = servo.update(FeatureSample(features, 1.0 / RATE))
        plant.step(out.alpha)
        if out.step is not None:
            rows.append((t, out.step, out.alpha, out.fallback))
    return servo, rows


def test_a_forced_solver_failure_falls_back_within_the_limits_and_recovers():
    from tactile_servo.core.bottle.ddmpc import StepStatus

    servo, rows = run_with_solver_faults(at_s=[0.203], duration_s=0.1)  # stamps off the edges
    inside = [r for r in rows if 0.203 <= r[0] < 0.303]
    outside = [r for r in rows if not 0.203 <= r[0] < 0.303]
    assert len(inside) == 15
    assert all(r[1].status is StepStatus.FALLBACK_SOLVER_FAILED and r[1].solver_status == "forced"
               and r[3] == "FALLBACK_SOLVER_FAILED" for r in inside)
    assert all(r[1].status is StepStatus.SOLVED and r[3] == "" for r in outside)
    cfg = servo.config.ddmpc
    alphas = np.array([r[2] for r in rows])
    assert np.all(np.isfinite(alphas)) and np.all(np.abs(alphas) <= cfg.u_max_rad)
    assert np.all(np.abs(np.diff(alphas)) <= cfg.du_max_rad + 1e-12)


def test_a_forced_timeout_solves_then_falls_back_even_with_the_budget_not_enforced():
    from tactile_servo.core.bottle.ddmpc import StepStatus

    _, rows = run_with_solver_faults(at_s=[0.2], duration_s=0.05, kind="timeout")
    inside = [r[1] for r in rows if 0.2 <= r[0] < 0.25]
    assert len(inside) > 0 and all(
        s.status is StepStatus.FALLBACK_OVER_TIME_BUDGET and s.solver_status.startswith("forced")
        and s.iterations > 0 for s in inside)


def test_interrupt_drops_the_past_window_and_holds_the_command_until_it_is_full_again():
    rng = np.random.default_rng(4)
    servo = DdmpcServo(collect(rng), servo_config())
    plant = LinearBottle(x0=(0.005, 0.0, 0.0))
    for _ in range(30):
        y = plant.output()
        out = servo.update(sample(True, y[0] + REF, y[1]))
        plant.step(out.alpha)
    held = servo.alpha
    servo.interrupt()
    outs = [servo.update(sample(True, REF + 0.005, 0.0)) for _ in range(servo.n)]
    assert [o.step is None for o in outs] == [True] * (servo.n - 1) + [False]
    assert all(o.alpha == held for o in outs[:-1])
    assert abs(outs[-1].alpha - held) <= servo.config.ddmpc.du_max_rad + 1e-12


def test_a_new_reference_set_while_running_moves_the_bottle_there_and_weights_are_refused():
    """Live retuning (set_parameters on the node): from the next control instant the servo
    regulates to the new reference; the QP's weights are structural and refused by name."""
    import dataclasses

    from tactile_servo.core.config import ConfigError

    rng = np.random.default_rng(1)
    cfg = servo_config()
    servo = DdmpcServo(collect(rng), cfg)
    plant = LinearBottle()
    run_servo(servo, plant, 150, rng)
    servo.retune(dataclasses.replace(cfg, reference_m=REF + 0.005))
    alphas = []
    for _ in range(450):  # 3 s
        y = plant.output() + rng.normal(0, (5e-5, 2e-4))  # the plant's c - REF
        out = servo.update(sample(True, y[0] + REF, y[1]))
        plant.step(out.alpha)
        alphas.append(out.alpha)
    assert abs(plant.output()[0] - 0.005) < 1e-3, plant.output()
    assert np.all(np.abs(np.diff(alphas)) <= cfg.ddmpc.du_max_rad + 1e-12)
    heavier = dataclasses.replace(cfg, ddmpc=dataclasses.replace(cfg.ddmpc, r_input=5.0))
    with pytest.raises(ConfigError, match="ddmpc.r_input.*structural"):
        servo.retune(heavier)
    assert servo.config.reference_m == REF + 0.005  # the refused change left it as it was


def test_the_moving_equilibrium_is_refused_with_the_incremental_form():
    from tactile_servo.core.config import ConfigError, validate

    cfg = servo_config()
    cfg.input_form, cfg.equilibrium_gain = "incremental", 10.0
    with pytest.raises(ConfigError, match="equilibrium_gain"):
        validate(cfg)


def test_the_data_summary_says_how_much_of_the_dataset_the_hankel_matrices_hold():
    data = collect(np.random.default_rng(2), samples=400)
    cfg = servo_config()
    cfg.ddmpc.data_length = 150
    servo = DdmpcServo(data, cfg)
    summary = servo.data_summary()
    assert summary.startswith(f"400 samples at {RATE:.1f} Hz, the newest N = 150 in the Hankel")
    assert servo.mpc.N == 150
    cfg.ddmpc.data_length = 1000  # more than the dataset holds: all of it
    assert DdmpcServo(data, cfg).mpc.N == 400
