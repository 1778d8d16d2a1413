"""The tactile Jacobian servo's rules one at a time, each against a hand-computed value: the
Demonstration's validation, the step sequencer (the NCC switch at its threshold, the first
step's and the look-back rule, the travel gate, time-outs, retreats and re-arming), the taught
velocity and slope, and the servo's law (eq. 4 with and without integral, anti-windup, the
clip, contact, the pull, the feed-forward, the excitation, the scans and the path prior).

Most use a pad of three tactels whose images lie on a circle in the zero-mean plane: the NCC of
the images at angles a and b is exactly cos(a - b), so which step matches is set by the angles;
with the identity Jacobian and no damping the pseudo-inverse is the identity, so eq. (4) is
``u = K (e + (1/T_i) int e dt)`` component by component."""
import math

import numpy as np
import pytest

from tactile_servo.core.pad.jacobian_servo import (Demonstration, DemonstrationError,
                                                   JacobianServo, JacobianServoConfig,
                                                   PadServoOutput, SequencerConfig, ServoStatus,
                                                   StepSequencer, taught_velocity,
                                                   taught_y_slope)
from tactile_servo.core.pad.ncc import normalized_cross_correlation
from tactile_servo.core.pad.path_jacobian import PathJacobian
from tactile_servo.core.pad.start_search import SearchPhase
from tactile_servo.core.pad.tactile_jacobian import (JacobianEstimator, JacobianEstimatorConfig,
                                                     UpdateStatus, damped_pseudo_inverse)

E1 = np.array([1.0, -1.0, 0.0]) / math.sqrt(2.0)  # orthonormal, zero mean
E2 = np.array([1.0, 1.0, -2.0]) / math.sqrt(6.0)
K = np.array([2.0, 3.0, 4.0])  # the law's gains here: distinct, so a swapped DoF shows
JUNK = 300.0  # an angle whose image matches none of the steps used below (|a - b| >= 60 deg)


def angle_image(deg: float) -> np.ndarray:
    """A 1 x 3 image at ``deg`` on the circle: total 30 (in contact), force 0.75 N."""
    t = math.radians(deg)
    return (10.0 + 3.0 * (math.cos(t) * E1 + math.sin(t) * E2)).reshape(1, 3)


def poses_along(steps, dy=0.001, y0=0.0, dz=0.0, droll=0.0):
    k = np.arange(steps, dtype=float)
    return np.column_stack([y0 + k * dy, k * dz, k * droll])


def angle_demo(angles, poses=None, rate=100.0) -> Demonstration:
    poses = np.zeros((len(angles), 3)) if poses is None else poses
    return Demonstration(np.array([angle_image(a) for a in angles]), rate, "rules", poses)


def linear_servo(demo, path=None, **top):
    """J = I, no damping (J^+ = I), no update, no contact floor, limits far away."""
    cfg = JacobianServoConfig(**{"update_jacobian": False, "contact_min": 0.0, **top})
    cfg.pi.damping = 0.0
    cfg.pi.gain = K.tolist()
    cfg.pi.max_velocity = [100.0, 100.0, 100.0]
    return JacobianServo(np.eye(3), demo, cfg, path), cfg


def error_of(demo, step, image):
    return demo.images[step].astype(float).ravel() - np.asarray(image, dtype=float).ravel()


def test_the_identity_jacobian_undamped_is_its_own_pseudo_inverse():
    # what the law tests below rely on: J^+ e is e exactly
    assert np.array_equal(damped_pseudo_inverse(np.eye(3), 0.0), np.eye(3))
    assert normalized_cross_correlation(angle_image(0), angle_image(40)) == \
        pytest.approx(math.cos(math.radians(40)))


# -- the demonstration --------------------------------------------------------------------------
def test_a_demonstration_has_its_steps_and_image_shape():
    demo = Demonstration(np.ones((2, 3, 4)), 50.0, "x", np.zeros((2, 3)))  # steps, rows, cols
    assert demo.steps == 2 and demo.shape == (3, 4)  # all three different: no index can hide
    assert Demonstration(np.ones((1, 3, 4)), 50.0, "x", np.zeros((1, 3))).steps == 1


@pytest.mark.parametrize("images", [np.ones((2, 12)), np.ones((2, 3, 4, 1)), np.ones((0, 3, 4))])
def test_images_that_are_not_steps_of_2d_frames_are_refused(images):
    with pytest.raises(DemonstrationError) as err:
        Demonstration(images, 50.0, "x", np.zeros((images.shape[0], 3)))
    assert err.value.field == "images"


def test_taught_poses_must_be_one_pose_per_step():
    with pytest.raises(DemonstrationError, match=r"shape \(2, 3\) expected") as err:
        Demonstration(np.ones((2, 3, 4)), 50.0, "x", np.zeros((3, 3)))
    assert err.value.field == "taught_poses"
    with pytest.raises(DemonstrationError):
        Demonstration(np.ones((2, 3, 4)), 50.0, "x", np.zeros((2, 2)))


@pytest.mark.parametrize("rate", [0.0, -1.0, -100.0, math.nan, math.inf])
def test_a_rate_that_is_not_positive_and_finite_is_refused(rate):
    with pytest.raises(DemonstrationError) as err:
        Demonstration(np.ones((2, 3, 4)), rate, "x", np.zeros((2, 3)))
    assert err.value.field == "rate_hz"


def test_any_positive_rate_is_accepted():
    assert Demonstration(np.ones((2, 3, 4)), 0.5, "x", np.zeros((2, 3))).rate_hz == 0.5


def test_a_demonstration_loads_with_or_without_the_pads_shape(tmp_path):
    demo = Demonstration(np.ones((2, 3, 4)), 50.0, "x", np.zeros((2, 3)))
    demo.save(tmp_path / "d.npz")
    assert Demonstration.load(tmp_path / "d.npz").shape == (3, 4)  # no shape: no check
    assert Demonstration.load(tmp_path / "d.npz", (3, 4)).steps == 2
    with pytest.raises(DemonstrationError, match="3 x 4 images, the pad is 4 x 3$"):
        Demonstration.load(tmp_path / "d.npz", (4, 3))


def test_a_demonstration_file_holding_pickled_objects_is_refused(tmp_path):
    # loading pickles runs code from the file: never
    np.savez(tmp_path / "p.npz", images=np.ones((2, 3, 4)), rate_hz=50.0,
             source=np.array([{"by": "someone"}], dtype=object), taught_poses=np.zeros((2, 3)))
    with pytest.raises(DemonstrationError, match="cannot read") as err:
        Demonstration.load(tmp_path / "p.npz")
    assert err.value.field == "file"


# -- the sequencer's state ----------------------------------------------------------------------
def test_a_fresh_sequencer_waits_at_step_0_off_the_path():
    seq = StepSequencer(angle_demo([0, 90]), SequencerConfig())
    assert seq.index == 0 and not seq.done and seq.failed_step is None
    assert seq.travel_origin is None and not seq.on_path and not seq.reacquiring
    assert seq.travel_rejections == 0 and seq.recoveries == 0 and seq.ncc_at_switch == []
    assert math.isnan(seq.last_ncc) and seq.step_started_s is None


def test_the_desired_image_is_the_current_step_and_the_last_one_past_the_end():
    demo = angle_demo([0, 40, 80, 120])
    seq = StepSequencer(demo, SequencerConfig())
    for k in range(4):
        seq.index = k
        assert np.array_equal(seq.desired, demo.images[k]) and not seq.done
    seq.index = 4
    assert seq.done and np.array_equal(seq.desired, demo.images[3])


def test_on_path_needs_an_origin_and_no_pending_retreat():
    seq = StepSequencer(angle_demo([0, 90]), SequencerConfig())
    seq.reacquiring = True
    assert not seq.on_path  # no origin
    seq.travel_origin = np.zeros(3)
    assert not seq.on_path  # a retreat waits for its match
    seq.reacquiring = False
    assert seq.on_path


def test_the_travel_measures_are_differences_from_the_taught_start():
    poses = poses_along(4, y0=0.005, dz=-0.0005, droll=0.01)  # y from 5 mm, not from 0
    seq = StepSequencer(angle_demo([0, 40, 80, 120], poses), SequencerConfig())
    assert seq.taught_travel(0) == pytest.approx([0.0, 0.0, 0.0], abs=1e-15)
    assert seq.taught_travel(2) == pytest.approx([0.002, -0.001, 0.02])
    assert seq.taught_travel(9) == pytest.approx([0.003, -0.0015, 0.03])  # past the end: last
    travel = np.array([0.0025, 0.0015, 0.005])
    assert seq.expected_travel(2) is None and seq.travel_error(travel) == 0.0
    assert seq.travel_lag(travel).tolist() == [0.0, 0.0, 0.0]  # off the path: no lag
    seq.travel_origin, seq.index = np.array([0.001, 0.002, 0.0]), 2
    assert seq.expected_travel(2) == pytest.approx([0.003, 0.001, 0.02])
    # taught travel to step 2 minus the travel since the origin (0.0015, -0.0005, 0.005)
    assert seq.travel_lag(travel) == pytest.approx([0.0005, -0.0005, 0.015])
    assert seq.travel_error(travel) == pytest.approx(math.hypot(0.0005, 0.0005))  # y, z only
    assert seq.travel_error(None) == 0.0


# -- switching ----------------------------------------------------------------------------------
def test_a_step_switches_at_the_threshold_exactly_and_not_just_below_it():
    demo = angle_demo([0, 90])
    image = angle_image(20)
    ncc = normalized_cross_correlation(demo.images[0], image)
    below = StepSequencer(demo, SequencerConfig(ncc_threshold=float(np.nextafter(ncc, 2.0))))
    assert below.observe(0.0, image) == ncc and below.index == 0
    at = StepSequencer(demo, SequencerConfig(ncc_threshold=ncc))
    assert at.observe(0.0, image) == ncc and at.index == 1 and at.ncc_at_switch == [ncc]
    assert at.step_started_s == 0.0


def test_the_paper_threshold_is_0_9():
    demo = angle_demo([0, 90])
    seq = StepSequencer(demo, SequencerConfig())  # 0.9
    seq.observe(0.0, angle_image(27))  # cos 27 deg = 0.891
    assert seq.index == 0
    seq.observe(0.01, angle_image(25))  # 0.906
    assert seq.index == 1


def test_without_first_step_ncc_the_first_step_needs_the_threshold_too():
    seq = StepSequencer(angle_demo([0, 90]), SequencerConfig(ncc_threshold=0.9))
    seq.observe(0.0, angle_image(60))  # NCC 0.5: not a match whatever first_step_ncc = 0 says
    assert seq.index == 0
    seq.observe(0.01, angle_image(20))
    assert seq.index == 1


def test_one_image_matches_max_steps_per_image_steps_in_a_row_and_no_more():
    same = angle_demo([0, 0, 0, 0, 0])
    for most, index in ((1, 1), (3, 3), (10, 5)):
        seq = StepSequencer(same, SequencerConfig(max_steps_per_image=most))
        seq.observe(0.0, angle_image(0))
        assert seq.index == index and len(seq.ncc_at_switch) == index
    seq = StepSequencer(angle_demo([0, 0, 90, 0]), SequencerConfig(max_steps_per_image=4))
    seq.observe(0.0, angle_image(0))
    assert seq.index == 2  # stops at the first step the image does not match


def test_the_look_back_refuses_an_image_closer_to_the_step_that_many_back():
    demo = angle_demo([0, 10, 20, 30, 8])
    one = StepSequencer(demo, SequencerConfig(lookback_steps=1))
    one.index = 1  # step 1 at 10 deg, step 0 at 0 deg
    one.observe(0.0, angle_image(3))  # 0.9925 with step 1, 0.9986 with step 0: behind
    assert one.index == 1
    one.observe(0.01, angle_image(7))  # nearer step 1 than step 0
    assert one.index == 2
    two = StepSequencer(demo, SequencerConfig(lookback_steps=2))
    two.index = 2  # step 2 at 20 deg, step 0 at 0 deg
    two.observe(0.0, angle_image(8))  # 0.978 with step 2, 0.990 with step 0: refused
    assert two.index == 2
    two.index = 1  # fewer steps than the look-back before it: the threshold alone (the last
    two.observe(0.0, angle_image(8))  # step, at 8 deg, is no step "back")
    assert two.index == 2


def test_an_image_as_close_to_the_step_back_as_to_the_step_is_accepted():
    seq = StepSequencer(angle_demo([0, 0, 90]), SequencerConfig(lookback_steps=1))
    seq.observe(0.0, angle_image(0))
    seq.observe(0.01, angle_image(0))  # steps 0 and 1 are the same image: equal NCC
    assert seq.index == 2


# -- the travel gate, the origin and reacquiring ------------------------------------------------
def test_the_travel_gate_accepts_at_its_window_and_counts_each_refusal():
    demo = angle_demo([0, 0, 0, 0, 0], poses_along(5))  # every image matches every step
    cfg = SequencerConfig(travel_window_m=0.001)
    seq = StepSequencer(demo, cfg)
    origin = np.array([0.003, 0.0, 0.0])
    seq.observe(0.0, angle_image(0), origin)
    assert seq.index == 1 and seq.travel_origin.tolist() == origin.tolist()
    travel = origin + np.array([0.0015, 0.0002, 0.0])  # 0.5 mm on, 0.2 mm up from step 1
    cfg.travel_window_m = seq.travel_error(travel)  # exactly at the window: accepted
    seq.observe(0.01, angle_image(0), travel)
    assert seq.index == 2 and seq.travel_rejections == 0
    seq.observe(0.02, angle_image(0), origin + np.array([0.003, 0.0, 0.0]))  # 1 mm off: no
    assert seq.index == 2 and seq.travel_rejections == 1
    cfg.travel_window_m = 0.0  # no gate: the paper's rule
    seq.observe(0.03, angle_image(0), origin + np.array([0.05, 0.0, 0.0]))
    assert seq.index == 3 and seq.travel_rejections == 1


def test_the_first_match_without_a_travel_takes_no_origin():
    seq = StepSequencer(angle_demo([0, 90]), SequencerConfig())
    seq.observe(0.0, angle_image(0))
    assert seq.index == 1 and seq.travel_origin is None and not seq.on_path
    assert seq.expected_travel(1) is None


def test_a_retreat_reacquires_with_first_step_ncc_and_no_gate_and_takes_a_new_origin():
    demo = angle_demo([0, 40, 80, 120], poses_along(4))
    cfg = SequencerConfig(step_timeout_s=0.1, recovery_steps=1, first_step_ncc=0.99,
                          travel_window_m=0.0005)
    seq = StepSequencer(demo, cfg)
    seq.observe(0.0, angle_image(0), np.array([0.002, 0.0, 0.0]))
    seq.observe(0.0, angle_image(40), np.array([0.003, 0.0, 0.0]))
    assert seq.index == 2 and seq.on_path
    seq.observe(0.2, angle_image(JUNK), np.array([0.003, 0.0, 0.0]))  # times out: back to 1
    assert seq.index == 1 and seq.reacquiring and not seq.on_path and seq.recoveries == 1
    assert seq.expected_travel(1) == pytest.approx([0.003, 0.0, 0.0])  # the old origin's
    assert seq.travel_lag(np.array([0.05, 0.0, 0.0])).tolist() == [0.0, 0.0, 0.0]
    seq.observe(0.2, angle_image(60), np.array([0.010, 0.001, 0.0]))  # 0.94 < 0.99
    assert seq.index == 1
    seq.observe(0.2, angle_image(40), np.array([0.010, 0.001, 0.0]))  # far off: no gate
    assert seq.index == 2 and not seq.reacquiring and seq.on_path
    assert seq.travel_origin == pytest.approx([0.009, 0.001, 0.0])  # travel - taught travel
    seq.observe(0.2, angle_image(60), np.array([0.011, 0.001, 0.0]))  # step 2: 0.94 >= 0.9
    assert seq.index == 3 and seq.travel_rejections == 0


# -- time-outs, retreats, re-arming -------------------------------------------------------------
def test_a_step_times_out_only_after_more_than_step_timeout_s():
    seq = StepSequencer(angle_demo([0, 90]), SequencerConfig(step_timeout_s=0.5))
    seq.observe(1.0, angle_image(JUNK))  # the clock starts at the first image, 1 s
    assert seq.step_started_s == 1.0
    assert not seq.timed_out(1.5) and seq.failed_step is None  # exactly 0.5 s: not yet
    assert seq.timed_out(1.5000001) and seq.failed_step == 0


def test_a_failed_sequencer_stays_failed_and_ignores_images():
    demo = angle_demo([0, 90])
    seq = StepSequencer(demo, SequencerConfig(step_timeout_s=0.1))
    seq.observe(0.0, angle_image(0))
    seq.observe(0.01, angle_image(JUNK))
    seq.observe(0.2, angle_image(JUNK))
    assert seq.failed_step == 1
    last = seq.last_ncc
    assert seq.observe(0.3, angle_image(90)) == last  # step 1's own image: not compared
    assert seq.index == 1 and seq.failed_step == 1 and seq.timed_out(0.4)


def test_a_finished_sequencer_never_times_out():
    seq = StepSequencer(angle_demo([0]), SequencerConfig(step_timeout_s=0.1))
    assert seq.observe(0.0, angle_image(0)) == pytest.approx(1.0) and seq.done
    assert not seq.timed_out(100.0) and seq.failed_step is None
    assert seq.observe(200.0, angle_image(JUNK)) == pytest.approx(1.0) and seq.index == 1


def walk(seq, t, upto, travel=None):
    """Show the demonstration's own images from the current step to ``upto``."""
    while seq.index < upto:
        seq.observe(t, angle_image(40.0 * seq.index), travel)


def test_retreats_go_recovery_steps_back_a_bounded_number_of_times_per_step():
    demo = angle_demo([0, 40, 80, 120, 160, 200], poses_along(6))
    seq = StepSequencer(demo, SequencerConfig(step_timeout_s=0.1, recovery_steps=2,
                                              recovery_attempts=2))
    at_rest = np.zeros(3)
    walk(seq, 0.0, 3, at_rest)
    for attempt, t in enumerate((0.2, 0.4), start=1):
        seq.observe(t, angle_image(JUNK), at_rest)  # step 3 stalls: back to 3 - 2 = 1
        assert seq.index == 1 and seq.failed_step is None and seq.recoveries == attempt
        assert seq.step_started_s == t and seq.reacquiring
        walk(seq, t, 3, at_rest)
    seq.observe(0.6, angle_image(JUNK), at_rest)  # attempts used up: the run fails there
    assert seq.failed_step == 3 and seq.index == 3 and seq.recoveries == 2


def test_a_one_step_retreat_goes_back_one_step_once():
    demo = angle_demo([0, 40, 80, 120, 160], poses_along(5))
    seq = StepSequencer(demo, SequencerConfig(step_timeout_s=0.1, recovery_steps=1,
                                              recovery_attempts=1))
    walk(seq, 0.0, 3, np.zeros(3))
    seq.observe(0.2, angle_image(JUNK), np.zeros(3))
    assert seq.index == 2 and seq.recoveries == 1 and seq.failed_step is None
    walk(seq, 0.2, 3, np.zeros(3))
    seq.observe(0.4, angle_image(JUNK), np.zeros(3))
    assert seq.failed_step == 3 and seq.recoveries == 1


def test_a_retreat_stops_at_step_1_once_anchored_and_at_step_0_before():
    demo = angle_demo([0, 40, 80, 120, 160], poses_along(5))
    cfg = SequencerConfig(step_timeout_s=0.1, recovery_steps=5)
    anchored = StepSequencer(demo, cfg)
    walk(anchored, 0.0, 3, np.zeros(3))
    anchored.observe(0.2, angle_image(JUNK), np.zeros(3))
    assert anchored.index == 1 and anchored.reacquiring  # the origin's step stays behind it
    loose = StepSequencer(demo, cfg)  # matched without a travel: no origin
    walk(loose, 0.0, 3)
    loose.observe(0.2, angle_image(JUNK))
    assert loose.index == 0 and not loose.reacquiring and loose.recoveries == 1


def test_rearm_retries_a_failed_step_and_refuses_if_none_failed():
    demo = angle_demo([0, 40, 80], poses_along(3))
    seq = StepSequencer(demo, SequencerConfig(step_timeout_s=0.1))  # no recovery
    assert seq.rearm() is False and seq.index == 0
    walk(seq, 0.0, 1, np.zeros(3))
    seq.observe(0.2, angle_image(JUNK), np.zeros(3))
    assert seq.failed_step == 1 and seq.recoveries == 0
    assert seq.rearm() is True
    assert seq.index == 1 and seq.failed_step is None and seq.step_started_s is None
    assert seq.recoveries == 0 and not seq.reacquiring  # the step itself: no retreat
    seq.observe(1.0, angle_image(JUNK), np.zeros(3))  # its time-out counts from here
    assert seq.failed_step is None
    assert seq.timed_out(1.2) and seq.failed_step == 1


# -- the taught velocity and slope --------------------------------------------------------------
def quadratic_demo():
    """y 1 mm per step, z = -0.1 k^2 mm, roll 0.01 k rad (the teacher's wobble), 100 Hz."""
    k = np.arange(5, dtype=float)
    poses = np.column_stack([k * 0.001, -1e-4 * k**2, 0.01 * k])
    return angle_demo([0, 40, 80, 120, 160], poses)


def test_the_taught_velocity_is_a_central_difference_one_sided_at_the_ends():
    v = taught_velocity(quadratic_demo(), 0.0015)  # 1.5 mm: one step either way
    # z: (z[k+1] - z[k-1]) * 100 Hz / 2 inside, (z1 - z0) * 100 and (z4 - z3) * 100 at the ends
    assert v[:, 0] == pytest.approx([0.1] * 5)
    assert v[:, 1] == pytest.approx([-0.01, -0.02, -0.04, -0.06, -0.07])
    assert v[:, 2].tolist() == [0.0] * 5  # roll: never a taught motion


def test_without_a_neighbour_within_the_span_the_taught_velocity_and_slope_are_zero():
    demo = quadratic_demo()
    assert not taught_velocity(demo, 0.0004).any()  # steps 1 mm apart
    assert not taught_y_slope(demo, 0.0004).any()


def test_the_taught_slope_at_the_last_step_is_one_sided():
    demo = quadratic_demo()
    slope = taught_y_slope(demo, 0.0015)
    images = demo.images.reshape(5, -1).astype(float)
    assert slope[4] == pytest.approx((images[4] - images[3]) / 0.001)
    assert slope[2] == pytest.approx((images[3] - images[1]) / 0.002)


def test_a_teach_run_that_doubled_back_still_indexes_within_the_demonstration():
    poses = np.column_stack([[0.0, 0.005, 0.001, 0.002], np.zeros(4), np.zeros(4)])
    demo = angle_demo([0, 40, 80, 120], poses)
    assert np.all(np.isfinite(taught_velocity(demo, 0.0001)))
    assert taught_y_slope(demo, 0.0001).shape == (4, 3)


# -- the law ------------------------------------------------------------------------------------
def test_eq_4_with_integral_time_integrates_the_error_from_the_second_image():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo)
    cfg.pi.integral_time_s = 0.2
    p = angle_image(130)  # NCC < 0 with step 0: it stays desired
    e = error_of(demo, 0, p)
    assert np.all(e != 0) and e.min() < 0 < e.max()
    outs = [servo.update(t, p) for t in (0.0, 0.01, 0.02)]
    assert all(o.status is ServoStatus.FOLLOWING and o.step == 0 for o in outs)
    # no time before the first image: u = K e; then int e dt = 0.01 e, 0.02 e over T_i = 0.2
    assert outs[0].velocity == pytest.approx(K * e, rel=1e-12)
    assert outs[1].velocity == pytest.approx(K * 1.05 * e, rel=1e-12)
    assert outs[2].velocity == pytest.approx(K * 1.10 * e, rel=1e-12)
    # the odometry: each command held until the next image
    assert servo.travel == pytest.approx(0.01 * (outs[0].velocity + outs[1].velocity))


def test_eq_4_without_integral_time_is_the_proportional_law():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo)
    cfg.pi.integral_time_s = 0.0
    p = angle_image(130)
    for t in (0.0, 0.01, 0.02):
        assert servo.update(t, p).velocity == pytest.approx(K * error_of(demo, 0, p), rel=1e-12)


def test_the_integral_is_frozen_while_a_command_saturates():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo)
    p = angle_image(130)
    e = error_of(demo, 0, p)
    cfg.pi.max_velocity = (1.02 * np.abs(K * e)).tolist()  # 1.05 K e is over it
    servo.retune(cfg)
    servo.update(0.0, p)
    assert servo.update(0.01, p).velocity == pytest.approx(np.sign(e) * 1.02 * np.abs(K * e))
    servo.update(0.02, p)  # saturated again: still nothing integrated
    cfg.pi.max_velocity = [100.0, 100.0, 100.0]
    servo.retune(cfg)
    assert servo.update(0.03, p).velocity == pytest.approx(K * 1.05 * e, rel=1e-9)


def test_a_command_exactly_at_its_limit_is_not_saturated():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo)
    p = angle_image(130)
    e = error_of(demo, 0, p)
    v2 = K * (e + (np.zeros(3) + e * 0.01) / 0.2)  # the second image's command, as the law
    cfg.pi.max_velocity = np.abs(v2).tolist()
    servo.retune(cfg)
    servo.update(0.0, p)
    assert np.array_equal(servo.update(0.01, p).velocity, v2)
    cfg.pi.max_velocity = [100.0, 100.0, 100.0]
    servo.retune(cfg)
    assert servo.update(0.02, p).velocity == pytest.approx(K * 1.10 * e, rel=1e-9)


def test_each_dof_is_clipped_to_its_limit_either_way():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo)
    cfg.pi.max_velocity = [1.0, 1.0, 1.0]
    servo.retune(cfg)
    p = angle_image(130)
    assert np.sign(error_of(demo, 0, p)).tolist() == [1.0, -1.0, 1.0]
    assert servo.update(0.0, p).velocity.tolist() == [1.0, -1.0, 1.0]


def test_contact_starts_at_contact_min_and_without_it_the_pad_backs_off_with_no_integral():
    demo = angle_demo([0, 90])
    p = angle_image(130)
    total = float(np.asarray(p, dtype=float).ravel().sum())
    servo, cfg = linear_servo(demo)
    cfg.contact_min = total
    assert servo.update(0.0, p).status is ServoStatus.FOLLOWING  # exactly at it: in contact
    cfg.contact_min = float(np.nextafter(total, math.inf))
    out = servo.update(0.01, p)
    assert out.status is ServoStatus.NO_CONTACT
    assert out.velocity.tolist() == [0.0, cfg.back_off_speed_m_s, 0.0]
    servo, cfg = linear_servo(demo)
    cfg.contact_min = 1.0
    e = error_of(demo, 0, p)
    servo.update(0.0, p)
    servo.update(0.01, p)  # 0.01 e integrated
    assert servo.update(0.02, np.zeros((1, 3))).status is ServoStatus.NO_CONTACT
    assert servo.update(0.03, p).velocity == pytest.approx(K * 1.05 * e, rel=1e-9)


def test_pause_rearm_and_the_force_watchdog_each_clear_the_integral():
    demo = angle_demo([0, 90])
    p = angle_image(130)
    e = error_of(demo, 0, p)
    servo, cfg = linear_servo(demo)
    servo.update(0.0, p)
    servo.update(0.01, p)
    servo.pause(True)
    assert servo.update(0.02, p).status is ServoStatus.PAUSED
    servo.pause(False)
    assert servo.update(0.03, p).velocity == pytest.approx(K * e, rel=1e-12)  # a fresh start
    servo, cfg = linear_servo(demo)
    cfg.sequencer.step_timeout_s = 0.05
    outs = [servo.update(0.01 * k, p) for k in range(7)]
    assert outs[-1].status is ServoStatus.FAILED and outs[-2].status is ServoStatus.FOLLOWING
    servo.rearm()
    out = servo.update(0.07, p)
    assert out.status is ServoStatus.FOLLOWING and out.velocity == pytest.approx(K * e, rel=1e-12)
    servo, cfg = linear_servo(demo)
    servo.update(0.0, p)
    servo.update(0.01, p)
    cfg.force.limit_n = 0.5  # the image carries 0.75 N
    servo.retune(cfg)
    assert servo.update(0.02, p).status is ServoStatus.FORCE_LIMIT
    cfg.force.limit_n = 20.0
    servo.retune(cfg)
    assert servo.update(0.03, p).velocity == pytest.approx(K * 1.05 * e, rel=1e-9)


def test_an_image_of_another_size_or_an_estimate_that_cannot_be_inverted_stops_the_pad():
    demo = angle_demo([0, 90])
    servo, _ = linear_servo(demo)
    out = servo.update(0.0, np.ones((1, 4)))  # finite, but 4 tactels
    assert out.status is ServoStatus.BAD_INPUT and out.velocity.tolist() == [0.0, 0.0, 0.0]
    assert servo.update(0.01, angle_image(130)).status is ServoStatus.FOLLOWING
    servo.estimator.J[:] = np.inf
    out = servo.update(0.02, angle_image(130))
    assert out.status is ServoStatus.BAD_JACOBIAN and "cannot be inverted" in out.message
    assert out.velocity.tolist() == [0.0, 0.0, 0.0]


def test_an_image_not_later_than_the_last_moves_no_odometry_and_teaches_nothing():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo, update_jacobian=True)
    p = angle_image(130)
    servo.update(0.0, p)
    assert servo.update(0.01, p).update is not None  # a real interval: an update
    travel = servo.travel.copy()
    for stamp in (0.01, 0.005):  # the same stamp, then one from the past
        assert servo.update(stamp, p).update is None
        assert np.array_equal(servo.travel, travel)


def test_the_excitation_is_a_square_wave_from_its_first_image_positive_at_its_start():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo)
    cfg.pi.gain = [0.0, 0.0, 0.0]
    servo.retune(cfg)
    for k in range(30):  # no excitation yet
        assert servo.update(k / 100.0, angle_image(130)).velocity.tolist() == [0.0, 0.0, 0.0]
    cfg.pi.excitation = [0.002, 0.0005, 0.01]
    cfg.pi.excitation_hz = [5.0, 7.0, 3.0]
    servo.retune(cfg)
    t0 = 0.37  # switched on here: the wave's phase counts from the first image it acts on
    amplitude, hz = np.array(cfg.pi.excitation), np.array(cfg.pi.excitation_hz)
    for k in range(60):  # k = 0: sin(0) = 0, the positive half
        t = t0 + k / 100.0
        v = servo.update(t, angle_image(130)).velocity
        expected = amplitude * np.where(np.sin(2.0 * math.pi * hz * (t - t0)) >= 0.0, 1.0, -1.0)
        assert v == pytest.approx(expected, abs=1e-15), k
    assert servo.update(t0 + 0.15, angle_image(130)).velocity == pytest.approx(
        [-0.002, 0.0005, 0.01])  # y in its second half-period, z and roll in their first


def test_the_feed_forward_adds_the_taught_velocity_at_the_desired_step_once_on_the_path():
    demo = quadratic_demo()  # taught velocity (0.1, [-0.01, -0.02, -0.04, -0.06, -0.07], 0)
    servo, cfg = linear_servo(demo, taught_slope_m=0.0015)
    cfg.pi.gain = [0.0, 0.0, 0.0]
    cfg.pi.feed_forward = True
    servo.retune(cfg)
    out = servo.update(0.0, angle_image(250))  # step 0 not matched: off the path, no motion
    assert out.step == 0 and out.velocity.tolist() == [0.0, 0.0, 0.0]
    for k, vz in enumerate([-0.02, -0.04, -0.06, -0.07]):
        out = servo.update(0.01 * (k + 1), angle_image(40 * k))  # step k matched: k + 1 desired
        assert out.step == k + 1 and out.velocity == pytest.approx([0.1, vz, 0.0]), k
    plain, cfg = linear_servo(demo, taught_slope_m=0.0015)
    cfg.pi.gain = [0.0, 0.0, 0.0]
    plain.retune(cfg)
    assert plain.update(0.0, angle_image(0)).velocity.tolist() == [0.0, 0.0, 0.0]  # off


def pull_servo(window, travel_gain=0.5, z_roll=(0.0, 0.0), y_off_path=False):
    poses = np.array([[0.005, 0.001, 0.0], [0.009, 0.004, 0.02]])  # step 1: 4 mm, 3 mm, 0.02
    demo = angle_demo([0, 90], poses)
    servo, cfg = linear_servo(demo)
    cfg.pi.travel_gain = travel_gain
    cfg.pi.travel_gain_z_roll = list(z_roll)
    cfg.pi.image_y_off_path = y_off_path
    cfg.sequencer.travel_window_m = window
    servo.retune(cfg)
    out = servo.update(0.0, angle_image(0))  # step 0 matched at travel 0: step 1 desired
    assert out.step == 1
    return out.velocity, K * error_of(demo, 1, angle_image(0)), poses[1] - poses[0]


def test_the_pull_adds_travel_gain_times_the_lag_and_replaces_the_image_y_only_off_the_path():
    v, law, lag = pull_servo(window=0.01)  # lag 5 mm within 10 mm: the image's y kept
    assert v == pytest.approx([law[0] + 0.5 * lag[0], law[1], law[2]])
    v, law, lag = pull_servo(window=0.001)  # beyond: the pull alone moves y
    assert v == pytest.approx([0.5 * lag[0], law[1], law[2]])
    v, law, lag = pull_servo(window=float(np.linalg.norm(lag[:2])))  # at the window: kept
    assert v == pytest.approx([law[0] + 0.5 * lag[0], law[1], law[2]])
    v, law, lag = pull_servo(window=0.0)  # no window: never off the path
    assert v == pytest.approx([law[0] + 0.5 * lag[0], law[1], law[2]])
    v, law, lag = pull_servo(window=0.001, travel_gain=0.0)  # no pull: nothing replaced
    assert v == pytest.approx(law)
    v, law, lag = pull_servo(window=0.001, y_off_path=True)  # the image's y kept anyway
    assert v == pytest.approx([law[0] + 0.5 * lag[0], law[1], law[2]])


def test_the_z_and_roll_pull_adds_their_gains_times_their_lags():
    v, law, lag = pull_servo(window=0.0, travel_gain=0.0, z_roll=(0.5, 0.25))
    assert lag[1:] == pytest.approx([0.003, 0.02])
    assert v == pytest.approx([law[0], law[1] + 0.5 * 0.003, law[2] + 0.25 * 0.02])


# -- scans --------------------------------------------------------------------------------------
def test_a_start_that_matches_the_first_step_is_not_scanned_even_below_the_scans_ncc():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo)
    cfg.search.range_m, cfg.search.retreat_range_m, cfg.search.ncc = 0.002, 0.003, 0.99
    out = servo.update(0.0, angle_image(20))  # 0.94: a match at 0.9, below the scan's 0.99
    assert out.status is ServoStatus.FOLLOWING and out.step == 1 and servo.search.scans == 0


def test_a_start_scan_moves_along_y_alone_and_ends_with_a_match_and_no_integral():
    demo = angle_demo([0, 90])
    servo, cfg = linear_servo(demo)
    cfg.search.range_m, cfg.search.retreat_range_m = 0.002, 0.003
    cfg.contact_min = 1.0
    for k in range(2):  # put down out of contact: backing off moves z, not y
        assert servo.update(0.01 * k, np.zeros((1, 3))).status is ServoStatus.NO_CONTACT
    for k in range(2, 5):
        out = servo.update(0.01 * k, angle_image(JUNK))
        assert out.status is ServoStatus.SEARCHING and out.step == 0
        assert out.velocity.tolist() == [cfg.search.speed_m_s, 0.0, 0.0]  # UP, within limits
        assert servo.sequencer.step_started_s == 0.01 * k  # the time-out waits for the scan
    assert servo.travel[1] > 0.0  # the scan is about y alone: it starts at y travel 0
    assert servo.search.range_m == 0.002 and servo.search.origin_y == 0.0  # the start's range
    out = servo.update(0.05, angle_image(0))  # matched on the way: the scan ends, the law acts
    assert out.status is ServoStatus.FOLLOWING and out.step == 1 and servo.search.done
    e = error_of(demo, 1, angle_image(0))
    assert out.velocity == pytest.approx(K * (e + e * 0.01 / 0.2), rel=1e-9)


def stall(servo, t0=0.02, frames=20):
    """Steps 0 and 1 matched at 0 and 0.01 s, then images matching nothing until a retreat."""
    servo.update(0.0, angle_image(0))
    servo.update(0.01, angle_image(40))
    for k in range(frames):
        t = t0 + 0.01 * k
        out = servo.update(t, angle_image(JUNK))
        if out.recoveries:
            return t, out
    raise AssertionError("no retreat")


def retreat_servo(range_m, retreat_range_m, gain=(0.0, 0.0, 0.0), path=None, **top):
    demo = angle_demo([0, 40, 80, 120], poses_along(4, dz=-0.0005))  # y 1 mm, z -0.5 mm/step
    servo, cfg = linear_servo(demo, path, **top)
    cfg.pi.gain = list(gain)
    cfg.sequencer.step_timeout_s = 0.05
    cfg.sequencer.recovery_steps = 1
    cfg.sequencer.recovery_attempts = 1
    cfg.search.range_m, cfg.search.retreat_range_m = range_m, retreat_range_m
    servo.retune(cfg)
    return servo, demo


@pytest.mark.parametrize("range_m,retreat_range_m,scan_range", [
    (0.002, 0.0, 0.002),  # the start's range serves the retreat too
    (0.0, 0.003, 0.003)])  # a retreat range alone
def test_a_retreat_scans_around_where_the_travel_puts_the_step_retreated_to(
        range_m, retreat_range_m, scan_range):
    servo, _ = retreat_servo(range_m, retreat_range_m)
    _, out = stall(servo)
    assert out.status is ServoStatus.SEARCHING and out.step == 1
    assert servo.search.range_m == scan_range
    # the origin was taken at travel 0: step 1 is 1 mm along y (its z, -0.5 mm, is no centre)
    assert servo.search.origin_y == pytest.approx(0.001)
    assert servo.search.phase is SearchPhase.GO
    assert out.velocity.tolist() == [servo.config.search.speed_m_s, 0.0, 0.0]


def test_without_a_scan_range_a_retreat_follows_at_once_with_the_integral_cleared():
    servo, demo = retreat_servo(0.0, 0.0, gain=K)
    t, out = stall(servo)
    assert out.status is ServoStatus.FOLLOWING and out.step == 1 and servo.search.scans == 0
    e = error_of(demo, 1, angle_image(JUNK))  # the step retreated to; only this interval's
    assert out.velocity == pytest.approx(K * (e + e * 0.01 / 0.2), rel=1e-6)


def test_a_retreat_without_a_path_jacobian_keeps_the_estimate():
    servo, _ = retreat_servo(0.0, 0.0, path_prior_always=False)
    _, out = stall(servo)
    assert out.status is ServoStatus.FOLLOWING and np.array_equal(servo.estimator.J, np.eye(3))


# -- the path Jacobian --------------------------------------------------------------------------
def path_of_steps(steps=4):
    """A window at each step of the demo below (1 mm apart), each its own Jacobian."""
    along = np.arange(steps) * 0.001
    J = np.array([(w + 2.0) * np.eye(3) + 0.1 * w * np.ones((3, 3)) for w in range(steps)])
    return PathJacobian(along, J, "rules")


def path_demo():
    # taught from y = 5 mm with z moving too: the windows count from the taught start along y
    return angle_demo([0, 40, 80, 120], poses_along(4, y0=0.005, dz=0.0003))


def test_the_path_prior_is_the_desired_steps_window_at_every_image_and_past_the_end():
    path = path_of_steps()
    servo, _ = linear_servo(path_demo(), path)
    for k in range(3):
        out = servo.update(0.01 * k, angle_image(40 * k))
        assert out.step == k + 1 and np.array_equal(servo.estimator.J, path.J[k + 1]), k
    assert servo.update(0.03, angle_image(120)).status is ServoStatus.COMPLETE
    assert np.array_equal(servo.estimator.J, path.J[3])
    assert servo.update(0.04, angle_image(120)).status is ServoStatus.COMPLETE


def test_the_updates_correction_rides_on_the_prior_and_a_reset_clears_it():
    path = path_of_steps()
    servo, cfg = linear_servo(path_demo(), path, update_jacobian=True,
                              estimator=JacobianEstimatorConfig(initial_weight=1e4))
    cfg.pi.gain = [0.0, 0.0, 0.0]
    cfg.pi.excitation = [0.002, 0.0005, 0.01]  # the motion the update learns from
    servo.retune(cfg)
    first = angle_image(0)
    servo.update(0.0, first)  # step 0 matched: step 1's window
    twin = JacobianEstimator(path.J[1], cfg.estimator)  # eq. 11-12 on the same data
    expected = twin.update((angle_image(10) - first).ravel(), 0.01 * np.array(cfg.pi.excitation))
    assert expected.status is UpdateStatus.UPDATED
    out = servo.update(0.01, angle_image(10))  # 0.87 with step 1: no switch
    assert out.step == 1 and out.update.status is UpdateStatus.UPDATED
    assert servo.estimator.J == pytest.approx(twin.J, rel=1e-12)
    correction = twin.J - path.J[1]
    cfg.estimator.min_step = 10.0  # no update at the next image
    out = servo.update(0.02, angle_image(40))  # step 1 matched: step 2's window + correction
    assert out.step == 2 and out.update.status is UpdateStatus.SKIPPED_SMALL_STEP
    assert servo.estimator.J == pytest.approx(path.J[2] + correction, rel=1e-12)
    cfg.estimator.min_step, cfg.estimator.max_drift = 0.0, 0.0  # any update now "diverges"
    out = servo.update(0.03, angle_image(30))
    assert out.step == 2 and out.update.status is UpdateStatus.RESET_DIVERGED
    assert np.array_equal(servo.estimator.J, path.J[2])  # the prior alone


def test_with_the_prior_at_retreats_only_the_estimate_restarts_at_the_step_retreated_to():
    path = path_of_steps()
    servo, demo = retreat_servo(0.0, 0.0, path=path, path_prior_always=False)
    servo.update(0.0, angle_image(0))
    assert np.array_equal(servo.estimator.J, np.eye(3))  # J(0) until a retreat
    stall(servo)
    assert servo.sequencer.index == 1 and np.array_equal(servo.estimator.J, path.J[1])


def test_a_retreat_from_the_last_step_restarts_the_estimate_at_its_window():
    # two steps: the retreat from step 1 cannot pass the origin's step, it stays at step 1
    path = path_of_steps(2)
    demo = angle_demo([0, 90], poses_along(2))
    servo, cfg = linear_servo(demo, path, path_prior_always=False)
    cfg.pi.gain = [0.0, 0.0, 0.0]
    cfg.sequencer.step_timeout_s, cfg.sequencer.recovery_steps = 0.05, 1
    servo.retune(cfg)
    servo.update(0.0, angle_image(0))
    for k in range(1, 10):
        out = servo.update(0.01 * k, angle_image(JUNK))
        if out.recoveries:
            break
    assert out.recoveries == 1 and servo.sequencer.index == 1
    assert np.array_equal(servo.estimator.J, path.J[1])


def test_the_taught_y_column_follows_the_desired_step_to_the_last_and_past_the_end():
    demo = angle_demo([0, 40, 80, 120], poses_along(4))
    servo, _ = linear_servo(demo, taught_y_column=True, taught_slope_m=0.0015)
    slope = taught_y_slope(demo, 0.0015)
    for k in range(4):  # the column is set from the step desired when the image comes
        out = servo.update(0.01 * k, angle_image(40 * k))
        assert np.array_equal(servo.estimator.J[:, 0], slope[k]), k
    assert out.status is ServoStatus.COMPLETE
    assert servo.update(0.04, angle_image(120)).status is ServoStatus.COMPLETE
    assert np.array_equal(servo.estimator.J[:, 0], slope[3])


# -- construction and the status ----------------------------------------------------------------
def test_a_demonstration_or_path_of_another_tactel_count_is_refused():
    one_step = Demonstration(np.ones((1, 2, 3)), 100.0, "x", np.zeros((1, 3)))  # 6 tactels
    with pytest.raises(DemonstrationError, match="6 tactels per image, the Jacobian has 3 rows"):
        JacobianServo(np.eye(3), one_step, JacobianServoConfig())
    wrong = PathJacobian(np.array([0.0]), np.ones((1, 4, 3)), "x")
    with pytest.raises(DemonstrationError) as err:
        JacobianServo(np.eye(3), angle_demo([0, 90]), JacobianServoConfig(), wrong)
    assert err.value.field == "path_jacobian"


def test_an_output_cannot_be_changed_once_made():
    out = PadServoOutput(np.zeros(3), ServoStatus.FOLLOWING, 0, 0.5, 1.0, None)
    with pytest.raises(AttributeError):  # frozen: what was published stays what was computed
        out.step = 3


def test_an_output_without_update_travel_or_recoveries_reports_zeros():
    values = PadServoOutput(np.zeros(3), ServoStatus.FOLLOWING, 2, 0.5, 1.0,
                            None).status_values(4)
    assert values["update"] == "NONE" and values["update_norm"] == 0.0
    assert values["travel_error"] == 0.0 and values["recoveries"] == 0
    assert values["step"] == 2 and values["steps_total"] == 4
    assert math.isnan(values["contact_force"])
