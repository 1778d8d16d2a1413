"""Paper 001's tactile Jacobian (eq. 11-12, 13-20) and its servo (eq. 4, step switching), on
synthetic images (no simulator): hand-worked updates, recovery of a known Jacobian, the PI law on
a linear pad, switching, and bad input."""
import math

import numpy as np
import pytest

from tactile_servo.core.pad.jacobian_servo import (Demonstration, DemonstrationError,
                                                   JacobianServo, JacobianServoConfig,
                                                   SequencerConfig, ServoStatus, StepSequencer)
from tactile_servo.core.pad.ncc import normalized_cross_correlation
from tactile_servo.core.pad.tactile_jacobian import (JacobianError, JacobianEstimator,
                                                     JacobianEstimatorConfig, UpdateStatus,
                                                     initial_jacobian)


def test_eq_11_12_equal_a_hand_worked_two_step_example():
    """J(0) = I, W(0) = I, rho = 0.5.
    Step 1: u = (1, 0), dp = (2, 1): J u = (1, 0), residual (1, 1), rho + u'Wu = 1.5,
      J(1) = [[1 + 1/1.5, 0], [1/1.5, 1]]; W(1) = (I - diag(1, 0) / 1.5) / 0.5 = diag(2/3, 2).
    Step 2: u = (0, 1), dp = (1, 3): J(1) u = (0, 1), residual (1, 2), W u = (0, 2), 0.5 + 2 = 2.5,
      J(2) = J(1) + [[0, 2/2.5], [0, 4/2.5]] = [[5/3, 0.8], [2/3, 2.6]];
      W(2) = (diag(2/3, 2) - diag(0, 4) / 2.5) / 0.5 = diag(4/3, 0.8)."""
    cfg = JacobianEstimatorConfig(rho=0.5, initial_weight=1.0, min_step=0.0, max_weight=1e9,
                                  max_drift=1e9)
    est = JacobianEstimator(np.eye(2), cfg)
    r1 = est.update([2.0, 1.0], [1.0, 0.0])
    assert r1.status is UpdateStatus.UPDATED and r1.residual_norm == pytest.approx(math.sqrt(2))
    assert est.J == pytest.approx(np.array([[1 + 1 / 1.5, 0.0], [1 / 1.5, 1.0]]))
    assert est.W == pytest.approx(np.diag([2 / 3, 2.0]))
    est.update([1.0, 3.0], [0.0, 1.0])
    assert est.J == pytest.approx(np.array([[5 / 3, 0.8], [2 / 3, 2.6]]))
    assert est.W == pytest.approx(np.diag([4 / 3, 0.8]))


def test_eq_20_recovers_a_known_jacobian_from_noisy_probes():
    rng = np.random.default_rng(1)
    J = rng.normal(0.0, 50.0, (40, 3))  # 40 tactels, 3 DoF
    dr = rng.normal(0.0, 1e-3, (30, 3))
    dp = dr @ J.T + rng.normal(0.0, 1e-3, (30, 40))
    J_hat = initial_jacobian(dr, dp)
    assert J_hat.shape == (40, 3)
    assert np.linalg.norm(J_hat - J) / np.linalg.norm(J) < 0.02


@pytest.mark.parametrize("dr,dp,cause", [
    (np.ones((2, 3)), np.ones((2, 40)), "N >= m"),  # fewer probes than DoF
    (np.outer(np.arange(1, 6), [1.0, 2.0, 3.0]), np.ones((5, 40)), "span"),  # all one direction
    (np.full((4, 3), np.nan), np.ones((4, 40)), "non-finite")])
def test_unusable_probes_are_refused_naming_the_cause(dr, dp, cause):
    with pytest.raises(JacobianError, match=cause):
        initial_jacobian(dr, dp)


def test_the_update_tracks_a_jacobian_that_changes_and_resets_when_it_diverges():
    rng = np.random.default_rng(2)
    J_true = rng.normal(0.0, 10.0, (8, 3))
    est = JacobianEstimator(J_true, JacobianEstimatorConfig(rho=0.95, initial_weight=1e6,
                                                            max_drift=5.0))
    J_new = J_true + rng.normal(0.0, 5.0, J_true.shape)  # the pad moved onto another bead
    for _ in range(200):
        u = rng.normal(0.0, 1e-3, 3)
        est.update(J_new @ u, u)
    assert np.linalg.norm(est.J - J_new) < 0.01 * np.linalg.norm(J_new)
    # a tiny step teaches nothing: skipped, and W does not wind up
    W = est.W.copy()
    assert est.update(np.ones(8), np.full(3, 1e-9)).status is UpdateStatus.SKIPPED_SMALL_STEP
    assert np.array_equal(est.W, W)
    # an outlier that would throw the estimate far away resets it
    r = est.update(np.full(8, 1e9), np.array([1e-3, 0.0, 0.0]))
    assert r.status is UpdateStatus.RESET_DIVERGED and np.array_equal(est.J, J_true)
    assert est.resets == 1


def test_bad_estimator_input_is_refused():
    est = JacobianEstimator(np.eye(3), JacobianEstimatorConfig())
    with pytest.raises(JacobianError):
        est.update(np.ones(2), np.ones(3))
    with pytest.raises(JacobianError):
        est.update(np.full(3, np.nan), np.ones(3))
    with pytest.raises(JacobianError):
        JacobianEstimator(np.zeros((3, 3)), JacobianEstimatorConfig())


# -- a synthetic pad on a row of beads, 5 x 8 tactels ------------------------------------------
def bead_image(y, z=0.0, roll=0.0, rows=5, cols=8, pitch=0.004, spacing=0.01):
    """Pressure under the pad at pose (y, z, roll): the bead profile along y, pressed deeper
    with z (pressure grows 20 % per mm), tilted across the rows with roll (10 % per 0.01 rad)."""
    x = (np.arange(cols) - (cols - 1) / 2) * pitch + y
    profile = 1.0 + np.cos(2 * np.pi * x / spacing)
    across = np.linspace(-1.0, 1.0, rows)[:, None]
    return (np.tile(profile, (rows, 1)) * (1.0 + 200.0 * z) * (1.0 + 10.0 * roll * across)
            * np.linspace(0.8, 1.2, rows)[:, None])


def test_ncc_is_1_with_itself_and_below_the_threshold_for_a_shifted_pattern():
    a = bead_image(0.0)
    assert normalized_cross_correlation(a, a) == pytest.approx(1.0)
    assert normalized_cross_correlation(a, 3.0 * a + 1.0) == pytest.approx(1.0)  # gain, offset
    assert normalized_cross_correlation(a, bead_image(0.004)) < 0.9  # one tactel pitch


def demo_along_y(steps=40, dy=2.5e-4):
    ys = np.arange(steps) * dy
    return Demonstration(np.array([bead_image(y) for y in ys]), 100.0, "synthetic",
                         np.column_stack([ys, np.zeros(steps), np.zeros(steps)])), ys


def numeric_jacobian(pose=(0.0, 0.0, 0.0), h=1e-7):
    """Central differences of the synthetic pad's image: 40 x 3."""
    pose = np.asarray(pose, dtype=float)
    cols = []
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        cols.append(((bead_image(*(pose + d)) - bead_image(*(pose - d))) / (2 * h)).ravel())
    return np.column_stack(cols)


def run_linear_pad(servo, demo, start, seconds=10.0, rate=100.0):
    """The pad follows its own velocity commands exactly."""
    pose, t = np.array(start, dtype=float), 0.0
    history = []
    for _ in range(int(seconds * rate)):
        out = servo.update(t, bead_image(*pose))
        history.append((t, pose.copy(), out))
        if out.status in (ServoStatus.COMPLETE, ServoStatus.FAILED):
            break
        pose += out.velocity / rate
        t += 1.0 / rate
    return history


def follow(update: bool):
    demo, ys = demo_along_y()
    cfg = JacobianServoConfig(update_jacobian=update, contact_min=0.0)
    cfg.pi.gain = [5.0, 5.0, 5.0]
    servo = JacobianServo(numeric_jacobian(), demo, cfg)  # taken at the start
    history = run_linear_pad(servo, demo, start=(5e-4, 2e-4, 0.0))  # starts 0.5 mm off
    v = np.array([h[2].velocity for h in history])
    assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= np.array(cfg.pi.max_velocity) + 1e-12)
    return history, ys


def test_the_updated_jacobian_follows_the_demonstration_across_a_bead():
    history, ys = follow(update=True)
    t, pose, last = history[-1]
    assert last.status is ServoStatus.COMPLETE, (last.step, last.message)
    # NCC >= 0.9 accepts an image up to 0.85 mm off along y on this pattern (0.9144 at 0.8 mm,
    # 0.8635 at 1 mm): the last step matches that far from its taught pose
    assert abs(pose[0] - ys[-1]) < 0.85e-3 and abs(pose[1]) < 1e-3 and abs(pose[2]) < 0.05


def test_the_fixed_jacobian_fails_where_the_bead_slope_turns():
    """Paper 001, Fig. 2: a Jacobian taken at the start is right only near it. Here the image's
    slope along y changes sign half a bead spacing (5 mm) on, and the fixed-Jacobian servo (the
    conventional one) gets stuck there; the updated one above goes on."""
    history, ys = follow(update=False)
    last = history[-1][2]
    assert last.status is ServoStatus.FAILED
    assert 2.5e-3 < ys[last.step] < 7.5e-3, ys[last.step]


def test_a_step_that_cannot_be_matched_fails_naming_it_and_the_pad_stops():
    demo, _ = demo_along_y(steps=5)
    images = demo.images.copy()
    images[3] = np.random.default_rng(3).random(images[3].shape)  # unreachable step 3
    demo = Demonstration(images, demo.rate_hz, "synthetic", demo.taught_poses)
    cfg = JacobianServoConfig(contact_min=0.0)
    cfg.pi.gain = [5.0, 5.0, 5.0]
    cfg.sequencer.step_timeout_s = 1.0
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    history = run_linear_pad(servo, demo, start=(0.0, 0.0, 0.0))
    last = history[-1][2]
    assert last.status is ServoStatus.FAILED and last.step == 3 and "step 3" in last.message
    assert np.array_equal(last.velocity, np.zeros(3))


def test_without_contact_it_backs_off_and_a_nan_frame_stops_it():
    """No contact: the pad lifts (+z is away from the object) and holds y and roll; a contact
    that does not come back within the step's time limit ends the run naming the step."""
    demo, _ = demo_along_y(steps=5)
    cfg = JacobianServoConfig(contact_min=1.0)
    cfg.sequencer.step_timeout_s = 0.5
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    out = servo.update(0.0, np.zeros((5, 8)))
    assert out.status is ServoStatus.NO_CONTACT and out.velocity[1] > 0
    assert out.velocity[0] == out.velocity[2] == 0
    bad = bead_image(0.0)
    bad[2, 2] = np.nan
    out = servo.update(0.01, bad)
    assert out.status is ServoStatus.BAD_INPUT and np.array_equal(out.velocity, np.zeros(3))
    for k in range(2, 60):
        out = servo.update(0.01 * k, np.zeros((5, 8)))
        if out.status is not ServoStatus.NO_CONTACT:
            break
    assert out.status is ServoStatus.FAILED and "step 0" in out.message, out
    assert 0.5 < 0.01 * k <= 0.52 and np.array_equal(out.velocity, np.zeros(3))


def test_sequencer_advances_at_the_threshold_only():
    demo, _ = demo_along_y(steps=3)
    seq = StepSequencer(demo, SequencerConfig(ncc_threshold=0.9))
    assert seq.observe(0.0, demo.images[0]) == pytest.approx(1.0) and seq.index == 1
    seq.observe(0.01, bead_image(0.004))  # far from step 1
    assert seq.index == 1
    seq.observe(0.02, demo.images[1])
    seq.observe(0.03, demo.images[2])
    assert seq.done and len(seq.ncc_at_switch) == 3


def test_the_travel_gate_refuses_a_match_where_the_pad_has_not_travelled():
    """A periodic pattern (beads every 10 mm): the image 10 mm on matches the step exactly, but
    the servo's own travel says the pad is not there, so the step is refused; where the travel
    agrees it is accepted. The first step takes the gate's origin."""
    demo, ys = demo_along_y(steps=60)  # 0.25 mm per step
    cfg = SequencerConfig(ncc_threshold=0.9, travel_window_m=0.002)
    seq = StepSequencer(demo, cfg)
    seq.observe(0.0, demo.images[0], travel=np.array([0.003, 0.0, 0.0]))
    assert seq.index == 1 and seq.travel_origin.tolist() == [0.003, 0.0, 0.0]
    for k in range(1, 40):  # travelled with the steps: every one accepted
        seq.observe(0.01 * k, demo.images[k], travel=np.array([0.003 + ys[k], 0.0, 0.0]))
    assert seq.index == 40 and seq.travel_rejections == 0
    aliased = bead_image(ys[40] + 0.010)  # one bead spacing on: the same image
    assert normalized_cross_correlation(aliased, demo.images[40]) > 0.999
    seq.observe(0.5, aliased, travel=np.array([0.003 + ys[40] + 0.010, 0.0, 0.0]))
    assert seq.index == 40 and seq.travel_rejections == 1
    assert seq.travel_error(np.array([0.003 + ys[40] + 0.010, 0.0, 0.0])) == \
        pytest.approx(0.010)
    plain = StepSequencer(demo, SequencerConfig(ncc_threshold=0.9))  # the paper's rule
    plain.index = 40
    plain.observe(0.5, aliased, travel=np.array([0.013, 0.0, 0.0]))
    assert plain.index == 41


def test_the_first_step_can_ask_for_a_closer_match():
    demo, _ = demo_along_y(steps=5)
    near = bead_image(0.0006)  # 0.6 mm off the taught start
    ncc = normalized_cross_correlation(near, demo.images[0])
    assert 0.9 < ncc < 0.99
    seq = StepSequencer(demo, SequencerConfig(ncc_threshold=0.9, first_step_ncc=0.99))
    seq.observe(0.0, near)
    assert seq.index == 0
    seq.observe(0.01, demo.images[0])
    assert seq.index == 1
    seq.observe(0.02, near)  # later steps: the paper's threshold
    assert seq.index == 2


def test_the_excitation_is_a_square_wave_per_dof_within_the_limits_and_the_pull_follows_travel():
    demo, ys = demo_along_y(steps=60)
    cfg = JacobianServoConfig(contact_min=0.0)
    cfg.pi.gain = [0.0, 0.0, 0.0]  # the excitation alone
    cfg.pi.excitation = [0.002, 0.0005, 0.01]
    cfg.pi.excitation_hz = [5.0, 7.0, 3.0]
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    v = np.array([servo.update(0.01 * k, demo.images[0]).velocity for k in range(100)])
    assert np.allclose(np.abs(v), [0.002, 0.0005, 0.01])
    flips = (np.diff(np.sign(v), axis=0) != 0).sum(axis=0)  # 2 per period over 1 s
    assert flips.tolist() == [9, 13, 5]
    assert np.allclose(v.mean(axis=0), 0.0, atol=[2.1e-4, 1e-4, 2.1e-3])
    cfg.pi.max_velocity = [0.001, 0.01, 0.05]
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    assert abs(servo.update(0.0, demo.images[0]).velocity[0]) == 0.001  # clipped
    # the pull: the desired step 5 mm (20 steps) ahead of the servo's travel
    cfg = JacobianServoConfig(contact_min=0.0)
    cfg.pi.gain = [0.0, 0.0, 0.0]
    cfg.pi.travel_gain = 2.0
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    first = servo.update(0.0, demo.images[0]).velocity  # matches step 0 at travel 0
    assert first[0] == pytest.approx(2.0 * ys[1])  # the next step's taught travel
    servo.sequencer.index = 20
    out = servo.update(0.01, demo.images[0])  # travelled first[0] * 0.01 s since
    assert out.velocity[0] == pytest.approx(2.0 * (ys[20] - first[0] * 0.01))
    assert out.velocity[1:].tolist() == [0, 0]


def test_the_taught_y_column_is_the_demonstrations_slope_where_the_pad_should_be():
    from tactile_servo.core.pad.jacobian_servo import taught_y_slope

    demo, ys = demo_along_y(steps=60)  # 0.25 mm per step
    slope = taught_y_slope(demo, 0.0005)
    k = 30
    expected = ((demo.images[k + 2] - demo.images[k - 2]) / (ys[k + 2] - ys[k - 2])).ravel()
    assert slope[k] == pytest.approx(expected)
    assert slope[0] == pytest.approx(((demo.images[2] - demo.images[0]) / ys[2]).ravel())
    cfg = JacobianServoConfig(contact_min=0.0, taught_y_column=True, taught_slope_m=0.0005)
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    servo.sequencer.index = k
    servo.update(0.0, demo.images[k])  # the first image: no update, the column set at step k
    assert servo.estimator.J[:, 0] == pytest.approx(slope[k])
    assert servo.estimator.J[:, 1:] == pytest.approx(numeric_jacobian()[:, 1:])


def test_with_the_stage_lag_modelled_the_update_learns_from_the_lagged_increment():
    """Eq. 5's u(k) is the commanded increment; with ``stage_time_constant_s`` the update is fed
    the increment a first-order lag of the commanded pose makes (and the odometry stays the
    command's)."""
    demo, _ = demo_along_y(steps=60)
    seen = {}
    for tau in (0.0, 0.02):
        cfg = JacobianServoConfig(contact_min=0.0, stage_time_constant_s=tau)
        cfg.pi.gain = [0.0, 0.0, 0.0]
        cfg.pi.excitation = [0.002, 0.0, 0.0]  # +2 mm/s along y for the first 0.1 s
        servo = JacobianServo(numeric_jacobian(), demo, cfg)
        inputs = []
        real = servo.estimator.update
        servo.estimator.update = lambda dp, u: (inputs.append(np.array(u)), real(dp, u))[1]
        for k in range(4):
            servo.update(0.01 * k, demo.images[0])
        seen[tau] = np.array(inputs)[:, 0]
        assert servo.travel[0] == pytest.approx(3 * 0.002 * 0.01)
    assert seen[0.0] == pytest.approx([2e-5, 2e-5, 2e-5])
    a = 1.0 - np.exp(-0.5)
    stage, expected = 0.0, []
    for k in range(1, 4):
        step = a * (k * 2e-5 - stage)
        stage += step
        expected.append(step)
    assert seen[0.02] == pytest.approx(expected)
    assert seen[0.02].sum() < seen[0.0].sum()


@pytest.mark.parametrize("images,poses,field", [
    (np.zeros((0, 5, 8)), np.zeros((0, 3)), "images"),
    (np.full((2, 5, 8), np.nan), np.zeros((2, 3)), "images"),
    (np.zeros((2, 5, 8)), np.zeros((3, 3)), "taught_poses")])
def test_bad_demonstrations_are_refused_naming_the_field(images, poses, field):
    with pytest.raises(DemonstrationError) as err:
        Demonstration(images, 100.0, "x", poses)
    assert err.value.field == field


def test_a_demonstration_of_another_size_is_refused(tmp_path):
    demo, _ = demo_along_y(steps=3)
    demo.save(tmp_path / "d.npz")
    assert Demonstration.load(tmp_path / "d.npz", (5, 8)).steps == 3
    with pytest.raises(DemonstrationError, match="the pad is 4 x 10"):
        Demonstration.load(tmp_path / "d.npz", (4, 10))
    with pytest.raises(DemonstrationError, match="cannot read"):
        Demonstration.load(tmp_path / "missing.npz")


def test_unusable_jacobian_files_and_estimates_are_refused_or_stop_the_pad(tmp_path):
    """A Jacobian file that is not an n x 3 finite, non-zero matrix is refused naming it; a
    rank-deficient estimate (the paper's y-only probes) still gives finite, bounded commands
    (the damped pseudo-inverse); an estimate that turns non-finite stops the pad."""
    from tactile_servo.core.pad.tactile_jacobian import JacobianError, JacobianFile

    for bad in (np.zeros((40, 3)), np.full((40, 3), np.nan), np.ones((40, 2))):
        with pytest.raises(JacobianError) as err:
            JacobianFile(bad, "all", "test")
        assert err.value.field == "J"
    (tmp_path / "broken.npz").write_bytes(b"not a zip")
    with pytest.raises(JacobianError) as err:
        JacobianFile.load(tmp_path / "broken.npz")
    assert err.value.field == "file"
    demo, _ = demo_along_y(steps=5)
    J = numeric_jacobian()
    rank_one = np.column_stack([J[:, 0], np.zeros((40, 2))])
    servo = JacobianServo(rank_one, demo, JacobianServoConfig(contact_min=0.0))
    out = servo.update(0.0, bead_image(5e-4))
    assert out.status is ServoStatus.FOLLOWING and np.all(np.isfinite(out.velocity))
    assert out.velocity[0] != 0.0 and np.all(out.velocity[1:] == 0.0)
    servo.estimator.J[:] = np.inf  # as if an update had gone wrong
    out = servo.update(0.01, bead_image(6e-4))  # the next update finds it and resets
    assert out.update.status is UpdateStatus.RESET_DIVERGED
    assert np.array_equal(servo.estimator.J, rank_one) and np.all(np.isfinite(out.velocity))
    fixed = JacobianServo(J, demo, JacobianServoConfig(contact_min=0.0, update_jacobian=False))
    fixed.estimator.J[:] = np.inf  # no update to catch it: the law refuses it
    out = fixed.update(0.0, bead_image(5e-4))
    assert out.status is ServoStatus.BAD_JACOBIAN and np.array_equal(out.velocity, np.zeros(3))


def test_new_pi_gains_and_limits_act_at_the_next_image_and_structural_changes_are_refused():
    """Live retuning (set_parameters on jacobian_servo): the next command uses the new gain and
    velocity limit; the estimator's forgetting factor is structural and refused by name."""
    import dataclasses

    from tactile_servo.core.config import ConfigError

    demo, _ = demo_along_y(steps=5)
    cfg = JacobianServoConfig(contact_min=0.0)
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    first = servo.update(0.0, bead_image(0.002))
    assert first.status is ServoStatus.FOLLOWING and abs(first.velocity[0]) > 1e-4
    twin = JacobianServo(numeric_jacobian(), demo, cfg)
    twin.update(0.0, bead_image(0.002))
    slow = dataclasses.replace(cfg, pi=dataclasses.replace(cfg.pi, gain=[1.0, 1.0, 1.0],
                                                           max_velocity=[1e-4, 1e-4, 1e-4]))
    servo.retune(slow)
    retuned, plain = servo.update(0.01, bead_image(0.002)), twin.update(0.01, bead_image(0.002))
    assert np.all(np.abs(retuned.velocity) <= 1e-4 + 1e-15)
    assert not np.allclose(retuned.velocity, plain.velocity)
    forgetful = dataclasses.replace(cfg, estimator=dataclasses.replace(
        cfg.estimator, rho=0.5))
    with pytest.raises(ConfigError, match="estimator.rho.*structural"):
        servo.retune(forgetful)


def test_a_paused_servo_stops_the_pad_and_a_halted_one_is_re_armed_at_its_failed_step():
    """What the node's ``~/pause`` and ``~/rearm`` call: paused, every image is answered with
    zero velocity (PAUSED) and nothing is learnt; a step that timed out halts the servo (FAILED,
    zero velocity, for every image after) until re-armed, when that step is tried again with
    its time-out counted anew; re-arming a servo that has not halted is refused."""
    from tactile_servo.core.pad.jacobian_servo import ServoStatus

    demo, _ = demo_along_y(steps=40)
    cfg = JacobianServoConfig(contact_min=0.0)
    cfg.sequencer.step_timeout_s = 0.05
    servo = JacobianServo(numeric_jacobian(), demo, cfg)
    assert servo.update(0.0, demo.images[0]).status == ServoStatus.FOLLOWING  # step 0 matched
    with pytest.raises(ValueError, match="not halted"):
        servo.rearm()
    assert servo.pause(True).startswith("paused")
    J = servo.estimator.J.copy()
    paused = [servo.update(0.01 * k, demo.images[30]) for k in range(1, 20)]  # 0.19 s
    assert {o.status for o in paused} == {ServoStatus.PAUSED}
    assert all(not o.velocity.any() for o in paused)
    assert np.array_equal(servo.estimator.J, J)  # nothing learnt while paused
    assert servo.pause(True) == "already paused"
    assert servo.pause(False) == "resumed at step 1"
    assert servo.update(0.2, demo.images[1]).status == ServoStatus.FOLLOWING  # no time-out
    far = [servo.update(0.2 + 0.01 * k, demo.images[35]) for k in range(1, 10)]
    assert far[-1].status == ServoStatus.FAILED and not far[-1].velocity.any()
    failed = servo.sequencer.index
    assert servo.rearm() == f"re-armed at step {failed} (failed at {failed})"
    assert servo.update(0.4, demo.images[failed]).status == ServoStatus.FOLLOWING
    assert servo.sequencer.index == failed + 1
