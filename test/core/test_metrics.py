"""Closed-loop metrics on synthetic runs with known answers."""
import numpy as np
import pytest

from tactile_servo.core.bottle.metrics import compute_metrics

T = np.arange(0, 10, 1 / 300)


def metrics(c, gap=None, alpha=None, pushes=(2.0, 6.0)):
    return compute_metrics(controller="x", seed=1, t=T, c_true=c,
                           gap=np.zeros_like(T) if gap is None else gap, t_cmd=T,
                           alpha=np.zeros_like(T) if alpha is None else alpha, reference_m=0.13,
                           disturbance_times_s=list(pushes), duration_s=10.0, wall_time_s=5.0,
                           settling_band_m=0.005)


def test_errors_settling_and_command_metrics():
    c = np.full_like(T, 0.13)
    c[(T >= 2.0) & (T < 3.0)] = 0.15  # out of the band for 1 s after the first push
    alpha = 0.01 * np.sign(np.sin(2 * np.pi * T))  # square wave: 20 jumps of 0.02 rad
    m = metrics(c, alpha=alpha)
    assert not m.bottle_fell and m.time_on_skin_s == 10.0
    assert m.max_abs_position_error_m == pytest.approx(0.02)
    assert m.rms_position_error_m == pytest.approx(0.02 * np.sqrt(1 / 10), rel=1e-2)
    assert m.settling_time_s[0] == pytest.approx(1.0, abs=1 / 300 + 1e-9)
    assert m.settling_time_s[1] == 0.0
    assert m.command_total_variation_rad == pytest.approx(np.abs(np.diff(alpha)).sum())
    assert m.realtime_factor == 2.0


def test_a_fall_ends_time_on_skin_and_unsettled_pushes_are_null():
    c = np.full_like(T, 0.13)
    gap = np.zeros_like(T)
    gap[T >= 7.0] = -0.3  # fell off the side: below the skin
    m = metrics(c, gap=gap)
    assert m.bottle_fell and m.time_on_skin_s == pytest.approx(7.0, abs=1 / 300)
    assert m.settling_time_s == [0.0, None]
    c2 = np.full_like(T, 0.13)
    c2[T >= 6.5] = 0.30  # rolled past the wrist end
    assert metrics(c2).bottle_fell
    c3 = np.full_like(T, 0.13)
    c3[T >= 6.0] = 0.2  # never back in the band
    assert metrics(c3).settling_time_s[1] is None


def test_back_in_the_band_only_at_the_end_of_the_window_is_not_settled():
    c = np.full_like(T, 0.13)
    c[(T >= 6.0) & (T < 9.95)] = 0.2  # back inside only for the last 50 ms of the run
    assert metrics(c).settling_time_s[1] is None
    c[(T >= 6.0) & (T < 9.8)] = 0.2  # ...and for the last 0.2 s: settled, 3.8 s after the push
    c[T >= 9.8] = 0.13
    assert metrics(c).settling_time_s[1] == pytest.approx(3.8, abs=1 / 300 + 1e-9)


def test_oscillation_leaves_out_the_push_recoveries_and_overshoot_is_the_swing_past_zero():
    e = 0.001 * np.sin(2 * np.pi * 3 * T)  # a 1 mm oscillation throughout
    after = (T >= 2.0) & (T < 2.5)
    e[after] += 0.02 * np.sin(np.pi * (T[after] - 2.0) / 0.25)  # +20 mm, then -20 mm: a swing
    m = metrics(0.13 + e)
    # the recovery (within 3 s of a push) is not oscillation: what is left is the 1 mm sine
    assert m.oscillation_rms_m == pytest.approx(0.001 / np.sqrt(2), rel=0.02)
    assert m.rms_position_error_m > 3 * m.oscillation_rms_m
    assert 0.019 <= m.overshoot_m[0] <= 0.021  # the 20 mm swing, give or take the sine
    # the second push moved nothing: its overshoot is the oscillation's own swing
    assert m.overshoot_m[1] == pytest.approx(0.001, abs=1e-4)
    assert abs(m.steady_error_m) < 1e-4  # a sine about the reference: no steady error
    biased = metrics(0.13 + 0.002 + e)
    assert biased.steady_error_m == pytest.approx(0.002, abs=1e-4)
    assert biased.oscillation_rms_m == pytest.approx(np.hypot(0.002, 0.001 / np.sqrt(2)),
                                                     rel=0.02)


def test_total_variation_at_a_common_rate_does_not_favour_a_held_input():
    """The same noisy command at 300 Hz, and held at 150 Hz: per sample the held one has half
    the jumps; at the common 50 Hz both are the same signal, sampled the same."""
    from tactile_servo.core.bottle.metrics import total_variation_at_rate

    rng = np.random.default_rng(1)
    fast = 0.01 * rng.standard_normal(len(T))
    held = np.repeat(fast[::2], 2)[:len(T)]
    assert np.abs(np.diff(held)).sum() < 0.6 * np.abs(np.diff(fast)).sum()
    a, b = total_variation_at_rate(T, fast, 50.0), total_variation_at_rate(T, held, 50.0)
    assert a == pytest.approx(b, rel=0.05)
    # a step: the same at any rate
    step = (T >= 5.0) * 0.1
    assert total_variation_at_rate(T, step, 50.0) == pytest.approx(0.1)
