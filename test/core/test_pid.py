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
    # from the held command, by the first-sample rule: its P term (3 * 0.03 rad) asks far more
    # than one rate-limited step, so the command moves exactly one step (r T) up from the held
    # one; resuming from rest, or jumping to the P term, would not
    step = params.pid.alpha_rate_limit_rad_s * first.sample.dt_s
    assert first.alpha == pytest.approx(moving[-1] + step, abs=1e-12)
    assert abs(first.alpha - moving[-1]) <= step + 1e-12
    controller.reset()
    assert controller.servo.alpha == params.pid.alpha_rest_rad


def collector(servo_cfg, excitation):
    from tactile_servo.core.bottle.pid import PidServo

    return PidServo(PidConfig(kp=3.0, kd=0.5, ki=0.0, alpha_limit_rad=0.2,
                              alpha_rate_limit_rad_s=2.0), servo_cfg, excitation)


def sample(k, c, v=0.0, contact=True):
    from tactile_servo.core.bottle.features import TactileFeatures
    from tactile_servo.core.bottle.servo import FeatureSample

    return FeatureSample(TactileFeatures(0.004 * k, contact, c, 0.0, v, 1.0, 1e-4, 4), 0.004)


def test_in_the_open_loop_window_the_command_is_the_excitation_alone_then_the_pid_resumes():
    """Data that show the plant: inside the window the command is alpha_rest plus the
    excitation, whatever the error; after it the PID answers the error again, starting from the
    command in force."""
    from tactile_servo.core.bottle.excitation import ExcitationConfig, excitation_signal
    from tactile_servo.core.bottle.pid import PidServoConfig

    excitation = ExcitationConfig(amplitude_rad=0.02, hold_s=0.05, rate_limit_rad_s=5.0, seed=3)
    servo = collector(PidServoConfig(open_loop_start_s=0.1, open_loop_duration_s=0.2),
                      excitation)
    reference = excitation_signal(excitation)
    inside, after = 0, None
    for k in range(80):
        c = 0.13 + 0.01 * math.sin(k / 7.0)  # an error the PID would answer
        out = servo.update(sample(k, c))
        t = 0.004 * k
        extra = reference.value(t)
        if 0.1 <= t < 0.1 + 0.2:
            assert out.alpha == pytest.approx(extra, abs=1e-15), k
            inside += 1
        elif inside and after is None:  # the first sample after it: the first-sample rule
            after = k
            step = float(np.clip(3.0 * (c - 0.13), -0.008, 0.008))
            assert out.alpha == pytest.approx(step + extra, abs=1e-12)
    assert inside >= 50 and after is not None  # 0.2 s at 4 ms (51 where the ends round in)


def test_the_open_loop_window_ends_early_once_the_body_strays():
    from tactile_servo.core.bottle.excitation import ExcitationConfig
    from tactile_servo.core.bottle.pid import PidServoConfig

    servo = collector(PidServoConfig(open_loop_start_s=0.0, open_loop_duration_s=10.0,
                                     open_loop_abort_m=0.02), ExcitationConfig())
    assert servo.update(sample(0, 0.14)).alpha == 0.0  # open loop: alpha_rest, no excitation
    assert servo.update(sample(1, 0.14)).alpha == 0.0
    caught = servo.update(sample(2, 0.16)).alpha  # 30 mm off: the PID takes over
    assert caught > 0.0
    # and keeps it (the window is over): a growing error moves the command on
    assert servo.update(sample(3, 0.17)).alpha == pytest.approx(caught + 0.008)
    # back within the abort distance inside the window's time: still the PID, not open loop
    out = servo.update(sample(4, 0.14))
    assert out.sampled and out.alpha == pytest.approx(caught + 0.008 - 0.008)


def test_a_contact_first_sample_acts_on_p_and_d_from_rest_then_on_increments():
    """The incremental law: a contact's first sample sets the command to rest + P + D whatever
    the command in force (no history for increments); later samples add kp de + ki dt e +
    kd de_dot."""
    cfg = PidConfig(kp=3.0, kd=1.0, ki=2.0, alpha_limit_rad=1.0, alpha_rate_limit_rad_s=100.0,
                    alpha_rest_rad=0.002)
    pid = IncrementalPid(cfg, alpha0_rad=0.01)
    first = pid.step(True, 0.132, 0.001, DT)
    e1 = 0.132 - 0.13
    assert first == pytest.approx(0.002 + 3.0 * e1 + 1.0 * 0.001, abs=1e-15)
    second = pid.step(True, 0.133, 0.003, DT)
    e2 = 0.133 - 0.13
    assert second == pytest.approx(first + 3.0 * (e2 - e1) + 2.0 * DT * e2 + 1.0 * 0.002,
                                   abs=1e-15)


def test_the_excitation_is_added_in_contact_only_and_never_enters_the_pid():
    from tactile_servo.core.bottle.excitation import ExcitationConfig
    from tactile_servo.core.bottle.pid import PidServoConfig

    excited = collector(PidServoConfig(), ExcitationConfig(amplitude_rad=0.02, hold_s=0.02,
                                                           rate_limit_rad_s=5.0, seed=3))
    plain = collector(PidServoConfig(), ExcitationConfig())
    differed = 0
    for k in range(60):
        contact = k < 40
        a = excited.update(sample(k, 0.135, contact=contact))
        b = plain.update(sample(k, 0.135, contact=contact))
        assert excited.pid.alpha == plain.pid.alpha  # the PID's own state: the same
        if contact:
            differed += a.alpha != b.alpha
        else:
            assert a.alpha == b.alpha  # no contact: rest, with no excitation
    assert differed > 20


def test_a_multisine_peaks_at_its_amplitude_with_its_power_in_its_band():
    from tactile_servo.core.bottle.excitation import (MULTISINE_SPAN_S, ExcitationConfig,
                                                      excitation_signal)
    from tactile_servo.core.config import ConfigError, from_flat

    cfg = ExcitationConfig(kind="multisine", amplitude_rad=0.03, low_hz=0.5, high_hz=8.0,
                           components=10, seed=4)
    signal = excitation_signal(cfg)
    t = np.arange(0.0, MULTISINE_SPAN_S, 0.001)
    values = np.array([signal.value(x) for x in t])
    assert np.abs(values).max() == pytest.approx(0.03, rel=1e-9)
    spectrum = np.abs(np.fft.rfft(values))
    f = np.fft.rfftfreq(len(values), 0.001)
    inside = (f >= 0.45) & (f <= 8.5)
    assert np.sum(spectrum[inside] ** 2) > 0.98 * np.sum(spectrum ** 2)
    again = excitation_signal(cfg)
    assert [again.value(x) for x in (0.1, 1.7)] == [signal.value(x) for x in (0.1, 1.7)]
    with pytest.raises(ConfigError, match="low_hz"):
        from_flat(ExcitationConfig, {"kind": "multisine", "low_hz": 9.0, "high_hz": 8.0})


def test_the_pid_starts_and_resets_at_its_rest_tilt():
    """A non-zero ``alpha_rest_rad``: the servo starts there, and its reset goes back there (it
    used to start and reset at 0 whatever the rest)."""
    from tactile_servo.core.bottle.pid import PidServo, PidServoConfig

    servo = PidServo(PidConfig(alpha_rest_rad=0.05), PidServoConfig())
    assert servo.alpha == 0.05 and servo.pid.alpha == 0.05
    servo.pid.alpha = servo.alpha = -0.1  # somewhere else
    servo.reset()
    assert servo.alpha == 0.05 and servo.pid.alpha == 0.05
