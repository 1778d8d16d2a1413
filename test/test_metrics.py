"""Closed-loop metrics on synthetic runs with known answers."""
import numpy as np
import pytest

from tactile_servo.core.metrics import compute_metrics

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
