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


# -- the edges of each definition, on a grid of exact binary fractions (1/64 s) ----------------
G = np.arange(0, 640) / 64.0  # 0 .. 9.984 s, every stamp exact


def exact(c, pushes=(), gap=None, t=G, t_cmd=None, alpha=None, wall=5.0, ref=0.0, **kw):
    return compute_metrics(controller="x", seed=1, t=t, c_true=c,
                           gap=np.zeros_like(t) if gap is None else gap,
                           t_cmd=t if t_cmd is None else t_cmd,
                           alpha=np.zeros_like(t) if alpha is None else alpha,
                           reference_m=ref, disturbance_times_s=list(pushes), duration_s=10.0,
                           wall_time_s=wall, **kw)


def test_the_sample_off_the_skin_is_no_error_and_time_on_counts_from_the_first_sample():
    t = G[64:]  # a bag that starts at 1 s
    c = np.full_like(t, 0.13)
    c[t >= 7.0] = 0.30  # past the wrist end from 7 s
    m = exact(c, t=t, ref=0.13)
    assert m.bottle_fell and m.time_on_skin_s == 6.0  # 7 - 1
    assert m.max_abs_position_error_m == 0.0 and m.rms_position_error_m == 0.0
    assert m.oscillation_rms_m == 0.0 and m.steady_error_m == 0.0  # the off samples left out


def test_an_excused_window_is_neither_a_fall_nor_an_error():
    c = np.full_like(G, 0.13)
    gap = np.zeros_like(G)
    lifted = (G >= 2.0) & (G < 3.0)
    gap[lifted], c[lifted] = 0.05, 0.2  # lifted off, and away from the set point
    m = exact(c, gap=gap, ref=0.13, excused_windows_s=[(2.0, 3.0)])
    assert not m.bottle_fell and m.time_on_skin_s == 10.0
    assert m.max_abs_position_error_m == 0.0
    gap[G == 3.0] = 0.05  # the first sample after the window: a fall
    assert exact(c, gap=gap, ref=0.13, excused_windows_s=[(2.0, 3.0)]).bottle_fell


def test_settling_at_the_band_and_the_dwell_exactly():
    c = np.zeros_like(G)
    c[(G >= 2.0) & (G < 3.0)] = 0.01
    c[(G >= 3.0) & (G < 4.0)] = 0.005  # exactly at the 5 mm band: inside
    m = exact(c, pushes=[2.0], settling_band_m=0.005)
    assert m.settling_time_s == [1.0]
    # back inside for exactly the dwell at the end of the window: settled
    late = np.where(G >= 2.0, 0.01, 0.0)
    late[G > G[-1] - 0.125] = 0.0
    assert exact(late, pushes=[2.0], settling_dwell_s=0.125).settling_time_s == \
        [pytest.approx(G[-1] - 0.125 + 1 / 64 - 2.0)]
    late[G == G[-1] - 0.125 + 1 / 64] = 0.01  # one sample less inside: not yet
    assert exact(late, pushes=[2.0], settling_dwell_s=0.125).settling_time_s == [None]


def test_each_push_window_ends_at_the_next_push():
    c = np.zeros_like(G)
    c[(G >= 2.0) & (G < 4.5)] = 0.01  # outside from the first push past the second
    m = exact(c, pushes=[2.0, 4.0, 6.0])
    assert m.settling_time_s == [None, 0.5, 0.0]
    assert exact(np.zeros_like(G), pushes=[11.0]).settling_time_s == [None]  # after the end
    # a fall exactly when the next push comes: the window it ends is not settled
    gap = np.where(G >= 4.0, 0.05, 0.0)
    assert exact(np.zeros_like(G), gap=gap, pushes=[2.0, 4.0]).settling_time_s == [None, None]
    assert exact(np.zeros_like(G), gap=gap, pushes=[2.0, 4.0]).overshoot_m == [None, None]


def test_the_push_sample_itself_is_no_quiet_sample():
    c = np.zeros_like(G)
    c[G == 2.0] = 0.01
    m = exact(c, pushes=[2.0])
    assert m.oscillation_rms_m == 0.0
    c[G == 2.0 + 3.0] = 0.01  # the first sample after the recovery window is quiet again
    assert exact(c, pushes=[2.0]).oscillation_rms_m == pytest.approx(0.01 / np.sqrt(
        np.sum((G >= 1.0) & ~((G >= 2.0) & (G < 5.0)))))


def test_overshoot_is_zero_without_a_crossing_and_on_the_reference():
    bump = np.where((G >= 2.0) & (G < 2.5), 0.01, 0.0)  # out and back, never past zero
    assert exact(0.13 + bump, pushes=[2.0], ref=0.13).overshoot_m == [0.0]
    assert exact(np.full_like(G, 0.13), pushes=[2.0], ref=0.13).overshoot_m == [0.0]
    swing = bump - np.where((G >= 2.5) & (G < 3.0), 0.004, 0.0)
    assert exact(0.13 + swing, pushes=[2.0], ref=0.13).overshoot_m == \
        [pytest.approx(0.004, abs=1e-15)]


def test_command_rates_with_held_stamps_two_samples_and_the_realtime_factor():
    one = exact(np.zeros_like(G), t_cmd=np.zeros(3), alpha=np.array([0.0, 0.1, 0.2]),
                wall=0.5)
    assert one.command_rms_rate_rad_s == 0.0  # no time between the commands: no rate
    assert one.realtime_factor == 20.0  # 10 s in 0.5 s
    from tactile_servo.core.bottle.metrics import total_variation_at_rate

    assert total_variation_at_rate(np.array([0.0, 0.1]), np.array([0.0, 0.01]), 50.0) == 0.01
    assert total_variation_at_rate(np.array([0.0]), np.array([0.3]), 50.0) == 0.0
    # a command that alternates at every 50 Hz stamp: every 50 Hz sample sees a change (at
    # 25 Hz none would)
    t = np.arange(26) / 50.0  # 0 .. 0.5 s
    alpha = 0.01 * (np.arange(26) % 2)
    assert total_variation_at_rate(t, alpha, 50.0) == pytest.approx(0.01 * 25)
    # held between stamps (zero-order hold): a step half way is counted once, at its stamp
    assert total_variation_at_rate(np.array([0.0, 0.25, 0.5]), np.array([0.0, 0.0, 0.02]),
                                   50.0) == 0.02


def test_the_command_rate_is_the_rms_of_its_differences_over_their_time():
    alpha = 0.1 * G  # a ramp of 0.1 rad/s
    m = exact(np.zeros_like(G), alpha=alpha)
    assert m.command_rms_rate_rad_s == pytest.approx(0.1)
    assert m.command_total_variation_rad == pytest.approx(0.1 * G[-1])
    wobble = np.where(np.arange(len(G)) % 2, 0.001, 0.0)  # +-1 mrad per 1/64 s: 64 mrad/s
    assert exact(np.zeros_like(G), alpha=wobble).command_rms_rate_rad_s == pytest.approx(0.064)


def test_a_gap_at_the_tolerance_is_off_the_skin_and_the_default_dwell_is_a_tenth():
    gap = np.zeros_like(G)
    gap[G >= 5.0] = 0.005
    assert exact(np.zeros_like(G), gap=gap, gap_tolerance_m=0.005).bottle_fell
    c = np.where(G >= 2.0, 0.01, 0.0)
    c[G > G[-1] - 0.15] = 0.0  # back inside for the last 0.15 s: settled with 0.1 s of dwell
    first_inside = G[G > G[-1] - 0.15][0]
    assert exact(c, pushes=[2.0]).settling_time_s == [first_inside - 2.0]


def test_overshoot_without_a_crossing_is_zero_even_where_the_error_never_returns_to_zero():
    e = np.where(G >= 2.0, 0.001, 0.0)
    e[(G >= 2.0) & (G < 2.5)] = 0.01  # out, and back to 1 mm: never past the reference
    assert exact(0.13 + e, pushes=[2.0], ref=0.13).overshoot_m == [0.0]
