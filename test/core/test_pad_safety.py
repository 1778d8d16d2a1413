"""The pad servo's safety and recovery rules, alone and in the servo: the contact-force limit
(the law backs off, the watchdog lifts), the retreat after a stalled step, the scan for the
taught start, and the path Jacobian's fit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tactile_servo.core.pad.contact_force import (ContactForceConfig, ContactForceLimit,
                                                  image_force_n)
from tactile_servo.core.pad.jacobian_servo import (Demonstration, JacobianServo,
                                                   JacobianServoConfig, ServoStatus)
from tactile_servo.core.pad.path_jacobian import PathJacobian, fit_path_jacobian
from tactile_servo.core.pad.start_search import SearchPhase, StartSearch, StartSearchConfig
from tactile_servo.core.pad.tactile_jacobian import JacobianError
from tactile_servo.core.pad.teach_motion import TeachMotion, TeachMotionConfig

from test_tactile_jacobian import demo_along_y, numeric_jacobian, run_linear_pad


def test_the_image_force_is_its_positive_pressures_times_the_tactel_area():
    image = np.full((5, 8), 10.0)  # 10 kPa on 40 tactels of 5 x 5 mm: 10 N
    assert image_force_n(image, 25e-6) == pytest.approx(10.0)
    image[0, :] = -3.0  # read-out offsets below zero are not pulls
    assert image_force_n(image, 25e-6) == pytest.approx(8.0)


def test_above_the_soft_limit_z_lifts_in_proportion_and_at_the_limit_the_watchdog_lifts():
    limit = ContactForceLimit(ContactForceConfig(limit_n=20.0, soft_fraction=0.8,
                                                 back_off_gain_m_s_n=0.002,
                                                 lift_speed_m_s=0.005))
    down = np.array([0.01, -0.01, 0.02])
    assert np.array_equal(limit.respect(down, 15.0), down)  # below 16 N: as commanded
    assert limit.respect(down, 18.0)[1] == pytest.approx(0.004)  # 2 N over: 4 mm/s up
    assert limit.respect(down, 18.0)[[0, 2]].tolist() == [0.01, 0.02]
    v, halted = limit.guard(down, 19.9)
    assert not halted and np.array_equal(v, down) and limit.halts == 0
    v, halted = limit.guard(down, 20.0)
    assert halted and v.tolist() == [0.0, 0.005, 0.0] and limit.halts == 1


def heavy_demo(scale: float, steps: int = 5) -> Demonstration:
    demo, _ = demo_along_y(steps=steps)
    return Demonstration(demo.images * scale, demo.rate_hz, "synthetic", demo.taught_poses)


def test_the_servo_reports_the_force_and_its_watchdog_overrides_every_state():
    """The synthetic pad's images integrate to about 1 N; a limit of 0.5 N is crossed at once:
    the pad is lifted whatever the law wanted, the status says so with the force."""
    demo = heavy_demo(1.0)
    cfg = JacobianServoConfig(contact_min=0.0)
    cfg.force.limit_n = 0.5
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    image = demo.images[0]
    out = servo.update(0.0, image)
    force = image_force_n(image, cfg.force.tactel_area_m2)
    assert force > 0.5
    assert out.status is ServoStatus.FORCE_LIMIT and "lifting" in out.message
    assert out.velocity.tolist() == [0.0, cfg.force.lift_speed_m_s, 0.0]
    values = out.status_values(demo.steps)
    assert values["contact_force"] == pytest.approx(force) and values["status"] == "FORCE_LIMIT"
    servo.pause(True)  # a paused pad pressing too hard is lifted too
    assert servo.update(0.01, image).status is ServoStatus.FORCE_LIMIT
    cfg.force.limit_n = 20.0
    servo.retune(cfg)
    servo.pause(False)
    out = servo.update(0.02, image)
    assert out.status is not ServoStatus.FORCE_LIMIT
    assert out.contact_force_n == pytest.approx(force)
    assert servo.force_limit.halts == 2


def unreachable_step_demo(step: int = 3) -> Demonstration:
    demo, _ = demo_along_y(steps=6)
    images = demo.images.copy()
    images[step] = np.random.default_rng(3).random(images[step].shape)
    return Demonstration(images, demo.rate_hz, "synthetic", demo.taught_poses)


def test_a_stalled_step_retreats_and_retries_a_bounded_number_of_times_then_fails():
    demo = unreachable_step_demo(3)
    cfg = JacobianServoConfig(contact_min=0.0)
    cfg.pi.gain = [5.0, 5.0, 5.0]
    cfg.sequencer.step_timeout_s = 0.5
    cfg.sequencer.recovery_steps = 2
    cfg.sequencer.recovery_attempts = 2
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    history = run_linear_pad(servo, demo, start=(0.0, 0.0, 0.0))
    steps = [out.step for _, _, out in history]
    last = history[-1][2]
    assert last.status is ServoStatus.FAILED and last.step == 3 and "step 3" in last.message
    assert servo.sequencer.recoveries == 2 and last.recoveries == 2
    # each retreat went back to step 1 (3 - 2), which matched again, then 2, then 3 timed out
    retreats = [k for k in range(1, len(steps)) if steps[k] < steps[k - 1]]
    assert len(retreats) == 2 and all(steps[k] == 1 for k in retreats)
    assert servo.rearm().startswith("re-armed at step 1 (failed at 3)")  # the same path
    assert servo.sequencer.recoveries == 3 and servo.sequencer.reacquiring


def test_without_recovery_a_time_out_fails_at_once():
    cfg = JacobianServoConfig(contact_min=0.0)
    cfg.pi.gain = [5.0, 5.0, 5.0]
    cfg.sequencer.step_timeout_s = 0.5
    servo = JacobianServo(numeric_jacobian(), unreachable_step_demo(3), cfg)
    history = run_linear_pad(servo, servo.sequencer.demo, start=(0.0, 0.0, 0.0))
    assert history[-1][2].status is ServoStatus.FAILED and servo.sequencer.recoveries == 0


def run_scan(search: StartSearch, ncc_of, y0: float, frames: int = 400, rate: float = 100.0):
    """The scan alone: travel integrates its y velocity, NCC from a profile of y."""
    y, phases = y0, []
    for _ in range(frames):
        v = search.velocity_y(y, ncc_of(y))
        phases.append(search.phase)
        if v is None:
            break
        y += v / rate
    return y, phases


def test_the_scan_goes_to_the_best_image_within_its_range():
    profile = lambda y: math.exp(-((y - 0.0025) / 0.001) ** 2)  # the taught image 2.5 mm on
    search = StartSearch(StartSearchConfig(range_m=0.003, speed_m_s=0.01))
    assert search.needed(profile(0.0))
    search.begin(0.0, 0.0)
    y, phases = run_scan(search, profile, 0.0)
    assert search.done and abs(y - 0.0025) <= 2e-4 + 1e-4  # arrived within arrive_m (+ a frame)
    assert [SearchPhase.UP, SearchPhase.DOWN, SearchPhase.RETURN] == \
        [p for k, p in enumerate(phases) if k == 0 or p is not phases[k - 1]][:3]
    assert search.best_ncc == pytest.approx(1.0, abs=0.01)


def test_a_scan_for_a_retreat_first_goes_to_where_the_travel_puts_the_step():
    profile = lambda y: math.exp(-((y - 0.011) / 0.001) ** 2)  # the step's image moved 1 mm
    search = StartSearch(StartSearchConfig(range_m=0.002, speed_m_s=0.01))
    search.begin(0.020, 0.010)  # at 20 mm; the travel puts the step at 10 mm
    y, phases = run_scan(search, profile, 0.020)
    assert phases[0] is SearchPhase.GO and search.done and abs(y - 0.011) <= 3e-4


def test_no_scan_when_the_start_already_looks_like_the_first_step():
    search = StartSearch(StartSearchConfig(range_m=0.003, ncc=0.9))
    assert not search.needed(0.95) and search.needed(0.5)
    assert not StartSearch(StartSearchConfig(range_m=0.0)).needed(0.0)


def test_the_servo_scans_for_its_start_and_then_follows():
    """Started 3 mm beside the taught start on the synthetic bead row (beads every 10 mm), the
    scan finds the start and the servo completes the demonstration."""
    demo, _ = demo_along_y(steps=30)
    cfg = JacobianServoConfig(contact_min=0.0)
    cfg.pi.gain = [20.0, 20.0, 20.0]
    cfg.sequencer.first_step_ncc = 0.99
    cfg.search.range_m = 0.004
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    history = run_linear_pad(servo, demo, start=(0.003, 0.0, 0.0))
    statuses = [out.status for _, _, out in history]
    assert statuses[0] is ServoStatus.SEARCHING and statuses[-1] is ServoStatus.COMPLETE
    assert servo.search.scans == 1 and servo.search.best_ncc > 0.95


def dithered_pass(image_of, steps=1000, speed=0.002, rate=100.0):
    """A pass along y with z and roll sine waves on it (TeachMotion's dither): the poses and
    ``image_of(pose)`` at each frame."""
    motion = TeachMotion(TeachMotionConfig(descend_m=0.0, settle_s=0.0, length_m=speed * steps
                                           / rate, speed_m_s=speed,
                                           dither=[0.0, 2e-4, 0.02], dither_hz=[1.0, 3.1, 4.7]))
    poses = np.array([motion.offset(k / rate) for k in range(steps)])
    return np.array([image_of(r) for r in poses]), poses


def test_the_path_fit_recovers_each_windows_jacobian_from_a_dithered_pass():
    """An image whose slope along y, depth and roll all change along the path (the pad's
    orders of magnitude: 1e4 kPa/m along y, 1e5 kPa/m in z, 1e3 kPa/rad in roll)."""
    rng = np.random.default_rng(5)
    scale = np.array([1e4, 1e5, 1e3])
    A, B = rng.standard_normal((40, 3)) * scale, rng.standard_normal((40, 3)) * scale

    def J_of_y(y):
        return A + 100.0 * y * B  # changes by its own size every 10 mm

    def image_of(r):  # integrates J_of_y along y at z = roll = 0, linear in z and roll
        y = r[0]
        return A[:, 0] * y + 50.0 * y**2 * B[:, 0] + J_of_y(y)[:, 1:] @ r[1:]

    images, poses = dithered_pass(image_of)
    path = fit_path_jacobian(images, poses, half_window_m=0.001, spacing_m=0.001)
    assert path.J.shape == (path.along_m.size, 40, 3) and path.along_m[0] == 0.0
    for w in (2, 10, 17):
        y = path.along_m[w]
        error = np.linalg.norm(path.at(y) - J_of_y(y), axis=0)
        assert np.all(error < 0.05 * np.linalg.norm(J_of_y(y), axis=0))  # each column within 5 %
    assert path.window(0.00149) == 1 and path.window(-1.0) == 0 and path.window(1.0) == \
        path.along_m.size - 1


def test_a_pass_without_dithers_cannot_be_fitted_per_window(tmp_path):
    steps = 200
    poses = np.column_stack([np.arange(steps) * 2e-5, np.zeros(steps), np.zeros(steps)])
    images = np.random.default_rng(1).random((steps, 40))
    with pytest.raises(JacobianError, match="no motion along every DoF"):
        fit_path_jacobian(images, poses, 0.0005, 0.001)
    bad = tmp_path / "bad.npz"
    np.savez(bad, along_m=np.zeros(2), J=np.zeros((3, 40, 3)), source="x")
    with pytest.raises(JacobianError, match="J"):
        PathJacobian.load(bad)


def test_the_probe_pass_is_the_teach_motion_with_sine_waves_riding_on_it():
    cfg = TeachMotionConfig(descend_m=0.002, approach_speed_m_s=0.01, settle_s=0.1,
                            length_m=0.01, speed_m_s=0.002, dither=[0.0, 2e-4, 0.02],
                            dither_hz=[1.0, 3.1, 4.7])
    plain = TeachMotion(TeachMotionConfig(**{**vars(cfg), "dither": [0.0, 0.0, 0.0]}))
    dithered = TeachMotion(cfg)
    start = dithered.traverse_start_s
    for tau in (0.1, start, start + 0.37, start + 2.2):
        into = max(tau - start, 0.0)
        expected = plain.offset(tau) + np.array([0.0, 2e-4 * math.sin(2 * math.pi * 3.1 * into),
                                                 0.02 * math.sin(2 * math.pi * 4.7 * into)])
        np.testing.assert_allclose(dithered.offset(tau), expected, atol=1e-12)
    from tactile_servo.core.config import ConfigError, from_flat
    with pytest.raises(ConfigError, match="dither"):
        from_flat(TeachMotionConfig, {"dither": [0.0, 1e-4]})


def test_the_watchdog_lifts_a_completed_pad_and_leaves_the_run_told_complete():
    demo = heavy_demo(1.0, steps=1)
    cfg = JacobianServoConfig(contact_min=0.0)
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    assert servo.update(0.0, demo.images[0]).status is ServoStatus.COMPLETE
    cfg.force.limit_n = 0.5
    servo.retune(cfg)
    out = servo.update(0.01, demo.images[0])
    assert out.status is ServoStatus.COMPLETE and "lifting" in out.message
    assert out.velocity.tolist() == [0.0, cfg.force.lift_speed_m_s, 0.0]
