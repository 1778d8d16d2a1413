"""Pinocchio IK on the simulator's URDF: FK against PyBullet, Jacobian, limits, bad targets."""
import math

import numpy as np
import pinocchio as pin
import pytest

from sim_bridge.bottle.arm_world import BottleWorld, WorldConfig
from tactile_servo.core.bottle.forearm_ik import ForearmIk, IkConfig, IkError
from tactile_servo.core.robot import ARM_JOINT_NAMES, arm_urdf_path

Q0 = np.array([-0.7, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def ik():
    return ForearmIk(arm_urdf_path(), IkConfig(), ARM_JOINT_NAMES, Q0)


def test_pinocchio_and_pybullet_agree_on_forward_kinematics(ik):
    world = BottleWorld(WorldConfig())
    p = world.sim
    links = {p.getJointInfo(world.arm, j)[12].decode(): j for j in range(p.getNumJoints(world.arm))}
    rng = np.random.default_rng(0)
    worst_p = worst_r = 0.0
    for _ in range(20):
        q = rng.uniform(world.lower, world.upper)
        for j, qj in zip(world.joint_ids, q):
            p.resetJointState(world.arm, j, qj)
        for name, index in links.items():
            state = p.getLinkState(world.arm, index, computeForwardKinematics=1)
            pos, rot = ik.frame_pose(q, name)
            worst_p = max(worst_p, float(np.abs(np.array(state[4]) - pos).max()))
            R_bullet = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            worst_r = max(worst_r, float(np.abs(R_bullet - rot).max()))
    world.close()
    assert worst_p < 1e-6 and worst_r < 1e-6


def test_jacobian_matches_finite_differences(ik):
    q = Q0 + np.array([0.1, -0.2, 0.3, 0.2, 0.1, 0.0, 0.0])
    p0, R0 = ik.forward(q)
    err, J = ik._error_and_jacobian(q, p0, R0)  # one pass: the error at q itself is zero
    assert np.allclose(err, 0.0, atol=1e-12)
    h = 1e-7
    for col, i in enumerate(ik.active):
        dq = q.copy()
        dq[i] += h
        p1, R1 = ik.forward(dq)
        assert np.allclose((p1 - p0) / h, J[:3, col], atol=1e-5)
        assert np.allclose(pin.log3(R1 @ R0.T) / h, J[3:, col], atol=1e-5)


@pytest.mark.parametrize("alpha", [-0.3, -0.1, 0.0, 0.05, 0.2, 0.3])
def test_tilt_is_reached_wrist_held_elbow_point_kept(ik, alpha):
    q = Q0.copy()
    for _ in range(200):  # velocity-limited: converge over several commands
        q = ik.solve(alpha, q, 1 / 300)
    assert ik.tilt(q) == pytest.approx(alpha, abs=1e-6)
    assert np.allclose(q[5:], Q0[5:])
    p, R = ik.forward(q)
    assert np.allclose(p, ik.reference_position, atol=1e-6)
    assert abs(R[1, 0]) < 1e-6 and R[2, 2] > 0.9  # no yaw, skin still up


def test_commands_respect_velocity_and_position_limits(ik):
    q = ik.solve(0.3, Q0, 1 / 300)
    assert np.all(np.abs(q - Q0) <= ik.max_velocity / 300 + 1e-12)
    assert np.all(q >= ik.lower) and np.all(q <= ik.upper)


def test_bad_targets_are_rejected_naming_the_field(ik):
    for alpha in (math.nan, math.inf, 0.5):
        with pytest.raises(IkError) as err:
            ik.solve(alpha, Q0, 1 / 300)
        assert err.value.field == "position[0]"
    with pytest.raises(IkError) as err:
        ik.solve(0.0, Q0, math.inf, position=np.array([2.0, 0.0, 0.9]))  # 2 m away
    assert err.value.field == "pose.position"


def test_a_reference_trajectory_moves_the_forearm_level(ik):
    # the elbow point can only move on the sphere the upper arm sweeps: a target on it
    target, _ = ik.forward(Q0 + np.array([0.15, 0.1, 0.0, -0.15, 0.0, 0.0, 0.0]))
    assert np.linalg.norm(target - ik.reference_position) > 0.04
    q = Q0.copy()
    for _ in range(300):
        q = ik.solve(0.0, q, 1 / 300, position=target)
    p, _ = ik.forward(q)
    assert np.allclose(p, target, atol=1e-4)
    assert ik.tilt(q) == pytest.approx(0.0, abs=1e-4)


def test_the_same_question_gets_the_same_answer_without_sharing_it(ik):
    """A held tilt asks the IK the same as last time: the cached answer is returned, as a copy."""
    q1 = ik.solve(0.05, Q0, 1 / 300)
    q2 = ik.solve(0.05, Q0, 1 / 300)
    assert np.array_equal(q1, q2) and q1 is not q2
    q2[0] += 1.0
    assert np.array_equal(ik.solve(0.05, Q0, 1 / 300), q1)
    assert not np.array_equal(ik.solve(0.06, Q0, 1 / 300), q1)  # another question


def test_a_stale_command_levels_the_forearm_at_its_rate_and_a_fresh_one_resumes():
    from tactile_servo.core.bottle.forearm_ik import (ForearmCommander, ForearmCommanderConfig,
                                                      StaleCommandConfig)

    cfg = ForearmCommanderConfig(stale=StaleCommandConfig(timeout_s=0.05, level_rate_rad_s=0.5))
    c = ForearmCommander(cfg)
    assert not c.is_stale(100.0)  # nothing to be stale before the first command
    for k in range(4):  # the forearm reaches 0.05 rad (velocity-limited per command)
        c.command(0.05, 1.0 + k / 300)
    start = c.ik.tilt(c.q)
    assert start == pytest.approx(0.05, abs=1e-6)
    assert not c.is_stale(1.04) and c.is_stale(1.07)
    stale_from = 1.0 + 3 / 300 + 0.05
    times = [stale_from + 0.01 * (k + 1) for k in range(14)]
    tilts = [c.ik.tilt(c.level(t)) for t in times]
    expected = [max(start - 0.5 * (t - stale_from), 0.0) for t in times]  # 0.5 rad/s, then level
    assert tilts == pytest.approx(expected, abs=1e-6)
    # the same instants asked for in another order of calls: the same tilts (time, not count)
    c2 = ForearmCommander(cfg)
    for k in range(4):
        c2.command(0.05, 1.0 + k / 300)
    c2.level(times[2])
    assert c2.ik.tilt(c2.level(times[5])) == pytest.approx(expected[5], abs=1e-6)
    assert np.all(c.q >= c.ik.lower) and np.all(c.q <= c.ik.upper)
    for k in range(3):  # fresh commands: back to the controller (velocity-limited)
        c.command(0.02, 1.3 + k / 300)
    assert not c.is_stale(1.32) and c.ik.tilt(c.q) == pytest.approx(0.02, abs=1e-6)
    off = ForearmCommander(ForearmCommanderConfig())  # timeout 0: never stale
    off.command(0.05, 1.0)
    assert not off.is_stale(1e6)


@pytest.mark.parametrize("target", [1e308, -1e308, 3.0e9, 1e20])
def test_a_huge_target_is_rejected_not_answered_with_nan(ik, target):
    """Found by test_fuzz: the damped least squares overflowed to NaN, and NaN compared as
    within tolerance."""
    q0 = np.zeros(7)
    with pytest.raises(IkError, match="pose.position"):
        ik.solve(0.0, q0, 0.01, np.array([target, 0.0, 0.5]))


def test_a_target_met_only_in_least_squares_stops_iterating_at_its_optimum():
    """5 joints for 6 task coordinates: a moved elbow point with a tilt is met in the
    least-squares sense; iterating on past the optimum (stall_ratio 0) changes nothing."""
    stalled = ForearmIk(arm_urdf_path(), IkConfig(), ARM_JOINT_NAMES, Q0)
    full = ForearmIk(arm_urdf_path(), IkConfig(stall_ratio=0.0), ARM_JOINT_NAMES, Q0)
    calls = []
    evaluate = stalled._error_and_jacobian
    stalled._error_and_jacobian = lambda *a: calls.append(1) or evaluate(*a)
    target = stalled.reference_position + np.array([0.003, 0.0, 0.003])
    q_stalled = stalled.solve(0.05, Q0, math.inf, target)
    q_full = full.solve(0.05, Q0, math.inf, target)
    assert len(calls) <= 6 < 1 + full.config.iterations
    assert np.max(np.abs(q_stalled - q_full)) < 1e-5
