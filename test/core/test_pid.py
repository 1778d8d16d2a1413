"""The incremental PID baseline alone."""
import math

import numpy as np
import pytest

from tactile_servo.core.bottle.pid import IncrementalPid, PidConfig

DT = 1 / 300


def test_incremental_form_equals_the_positional_pd_when_unsaturated():
    cfg = PidConfig(kp=3.0, kd=0.4, ki=0.0, alpha_limit_rad=1.0, alpha_rate_limit_rad_s=100.0)
    pid = IncrementalPid(cfg)
    rng = np.random.default_rng(1)
    for _ in range(200):
        c, v = 0.13 + rng.normal(0, 0.005), rng.normal(0, 0.02)
        alpha = pid.step(True, c, v, DT)
        assert alpha == pytest.approx(cfg.kp * (c - cfg.reference_m) + cfg.kd * v, abs=1e-12)


def test_on_the_position_the_derivative_is_the_first_difference_and_ignores_the_velocity():
    cfg = PidConfig(kp=3.0, kd=0.05, ki=0.0, alpha_limit_rad=1.0, alpha_rate_limit_rad_s=100.0,
                    derivative_input="position")
    pid = IncrementalPid(cfg)
    rng = np.random.default_rng(3)
    previous = None
    for k in range(200):
        c = 0.13 + rng.normal(0, 0.0005)  # small steps: below the rate limit
        alpha = pid.step(True, c, rng.normal(0, 1.0), DT)  # a wild velocity: not used
        e = c - cfg.reference_m
        e_dot = 0.0 if previous is None else (e - previous) / DT
        assert alpha == pytest.approx(cfg.kp * e + cfg.kd * e_dot, abs=1e-9), k
        previous = e


def test_integral_removes_a_constant_error_term():
    cfg = PidConfig(kp=0.0, kd=0.0, ki=2.0, alpha_limit_rad=1.0, alpha_rate_limit_rad_s=100.0)
    pid = IncrementalPid(cfg)
    for _ in range(300):
        alpha = pid.step(True, cfg.reference_m + 0.01, 0.0, DT)
    assert alpha == pytest.approx(2.0 * 0.01 * 299 * DT, rel=1e-9)


def test_output_is_saturated_rate_limited_and_finite_whatever_the_input():
    cfg = PidConfig(kp=100.0, kd=10.0, alpha_limit_rad=0.2, alpha_rate_limit_rad_s=1.0)
    pid = IncrementalPid(cfg)
    previous = 0.0
    rng = np.random.default_rng(2)
    for k in range(500):
        c = rng.choice([rng.normal(0.13, 0.05), math.nan, math.inf])
        alpha = pid.step(bool(k % 7), c, rng.normal(0, 1.0), DT)
        assert math.isfinite(alpha) and abs(alpha) <= 0.2
        assert abs(alpha - previous) <= 1.0 * DT + 1e-12
        previous = alpha


def test_without_contact_the_command_returns_to_rest():
    cfg = PidConfig(alpha_rest_rad=0.0, alpha_rate_limit_rad_s=1.0)
    pid = IncrementalPid(cfg, alpha0_rad=0.1)
    for _ in range(int(0.1 / DT) + 2):
        alpha = pid.step(False, math.nan, 0.0, DT)
    assert alpha == pytest.approx(0.0, abs=1e-12)


def test_a_paused_controller_holds_its_command_and_resumes_from_it_as_after_a_gap():
    """``TiltController.pause``: paused, every record is answered with the held command (rate 0)
    and the servo sees none; resumed, the servo starts again from that command with a fresh
    gate (as after an input gap); ``reset`` brings the servo back to rest."""
    from tactile_servo.core.bottle.features import TactileFeatures
    from tactile_servo.spec.bottle_nodes import PidControllerParams, pid_servo, tilt_controller

    params = PidControllerParams()
    params.pid.ki = 2.0
    controller = tilt_controller(params, pid_servo(params))

    def record(k, c):
        return TactileFeatures(0.004 * k, True, c, 0.0, 0.0, 1.0, 1e-4, 4)

    moving = [controller.answer(record(k, 0.13 + 0.01 * k)).alpha for k in range(1, 4)]
    assert controller.pause(True).startswith("paused")
    held = [controller.answer(record(k, 0.10)) for k in range(4, 8)]
    assert [a.alpha for a in held] == [moving[-1]] * 4 and all(a.paused for a in held)
    assert held[0].state() == (True, "paused: last command held")
    assert controller.counters()["paused"] is True
    assert controller.pause(False).startswith("resumed")
    first = controller.answer(record(100, 0.16))  # long after the last admitted stamp
    assert not first.sample.after_gap and first.sample.dt_s == pytest.approx(1 / 300)
    controller.reset()
    assert controller.servo.alpha == params.pid.alpha_rest_rad
