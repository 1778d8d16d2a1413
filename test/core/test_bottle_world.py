"""The PyBullet bottle world with its skin, in lockstep (no ROS)."""
import math

import numpy as np
import pytest

from sim_bridge.bottle.arm_world import JOINT_NAMES, BottleWorld, WorldConfig
from sim_bridge.bottle.simulation import BottleSimulation, BottleSimulationConfig
from tactile_servo.core.bottle.features import centre_of_pressure


def make_sim(c0=0.13, noise=False, seed=1, **world):
    cfg = BottleSimulationConfig(seed=seed)
    cfg.world.bottle.initial_position_m = c0
    for k, v in world.items():
        setattr(cfg.world.disturbance, k, v)
    if not noise:
        cfg.skin = cfg.skin.noise_free()
    return BottleSimulation(cfg)


def skin_tilt(world):
    """Angle between the skin normal and the vertical."""
    return math.acos(np.clip(world.skin_axis_world(2)[2], -1.0, 1.0))


# Positions over the whole skin: rows run 22.5 .. 242.5 mm; below ~40 mm the bottle (r = 35 mm)
# meets the upper arm, which is where the real arm's elbow is too.
@pytest.mark.parametrize("c0", np.round(np.linspace(0.04, 0.235, 9), 4))
def test_centre_of_pressure_matches_ground_truth_within_1_mm(c0):
    sim = make_sim(c0)
    errors, forces = [], []
    for _ in range(60):  # 0.2 s, the bottle settles onto the foam
        r = sim.step_frame()
    for _ in range(30):
        r = sim.step_frame()
        c, total = centre_of_pressure(r.frame.forces_n, sim.calibration.xy)
        errors.append(c[0] - r.truth.position_m)
        forces.append(total)
    cfg = sim.config.world
    weight = cfg.bottle.mass_kg * cfg.physics.gravity_m_s2 * math.cos(skin_tilt(sim.world))
    sim.close()
    assert np.max(np.abs(errors)) < 1e-3
    if c0 <= 0.2:  # beyond, the chamfered wrist end has no tactels at the sides of the line
        assert abs(np.mean(forces) - weight) / weight < 0.05


def test_frames_come_at_300_hz_of_sim_time():
    sim = make_sim()
    stamps = [sim.step_frame().frame.stamp_s for _ in range(30)]
    assert np.allclose(np.diff(stamps), 1 / 300, atol=1e-12)
    assert sim.time_s == pytest.approx(30 / 300)
    assert sim.skin.steps_per_frame == 4  # 1200 Hz physics, fixed step
    sim.close()


def test_same_seed_gives_identical_frames_and_another_seed_does_not():
    runs = []
    for seed in (7, 7, 8):
        sim = make_sim(noise=True, seed=seed, times_s=[0.05], impulses_n_s=[0.01])
        runs.append(np.array([sim.step_frame().frame.forces_n for _ in range(40)]))
        sim.close()
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_bottle_rolls_without_slipping():
    """Fitted acceleration on a 2 degree tilt against (2/3) g sin(alpha) (solid cylinder)."""
    cfg = WorldConfig()
    tilt = math.radians(2.0)
    q = list(cfg.arm.initial_positions_rad)
    q[3] -= tilt  # elbow: wrist end up, the bottle rolls towards the elbow
    cfg.arm.initial_positions_rad = q
    world = BottleWorld(cfg)
    for _ in range(120):
        world.step()
    alpha = math.pi / 2 - math.acos(np.clip(world.skin_axis_world(0)[2], -1, 1))
    t, c = [], []
    for _ in range(720):
        world.step()
        g = world.ground_truth()
        t.append(g.stamp_s)
        c.append(g.position_m)
    world.close()
    accel = 2 * np.polyfit(t, c, 2)[0]
    expected = -(2 / 3) * cfg.physics.gravity_m_s2 * math.sin(alpha)
    assert accel == pytest.approx(expected, rel=0.01)


def test_scheduled_push_changes_the_rolling_speed_by_impulse_over_1_5_m():
    sim = make_sim(times_s=[0.1], impulses_n_s=[0.02])
    before = [sim.step_frame().truth for _ in range(25)][-1]
    after = [sim.step_frame().truth for _ in range(15)][-1]  # 50 ms after the push
    sim.close()
    dv = after.velocity_m_s - before.velocity_m_s
    assert dv == pytest.approx(0.02 / (1.5 * 0.5), rel=0.1)


def test_joints_track_with_lag_and_velocity_limit():
    world = BottleWorld(WorldConfig())
    q0, _ = world.joint_state()
    target = q0.copy()
    elbow = JOINT_NAMES.index("elbow")
    target[elbow] += 0.05
    world.set_joint_command(target)
    tau = world.config.arm.tracking_time_constant_s
    for _ in range(int(tau / world.dt)):
        world.step()
    q, _ = world.joint_state()
    # first-order lag: ~63 % of a small step after one time constant
    assert 0.5 < (q[elbow] - q0[elbow]) / 0.05 < 0.75
    target[elbow] = q0[elbow] + 1.0  # a large step saturates at the velocity limit
    world.set_joint_command(target)
    speeds = []
    for _ in range(60):
        world.step()
        speeds.append(world.joint_state()[1][elbow])
    world.close()
    assert max(speeds) <= world.max_velocity[elbow] * 1.02
    assert max(speeds) > 0.9 * world.max_velocity[elbow]


def test_contacts_come_from_the_simulator_only():
    """Patches use contact points, not the bottle pose: without contact there is no load."""
    sim = make_sim()
    sim.world.sim.resetBasePositionAndOrientation(sim.world.bottle, [0, 0, 5.0], [0, 0, 0, 1])
    sim.world.step()
    assert sim.world.contact_patches() == []
    r = sim.step_frame()
    assert r.frame.forces_n.max() == 0.0 and r.truth.gap_m > 1.0
    sim.close()


def test_a_reset_puts_the_arm_and_the_bottle_back_while_the_clock_goes_on():
    """``reset_to_start`` (the simulator's ``~/reset``): after a push and a tilt, the bottle lies
    at its start at rest and the arm is at its initial joints; sim time continues; the bottle
    then settles as in a fresh world (the same ground truth)."""
    sim = make_sim(times_s=[0.05], impulses_n_s=[0.05])
    try:
        q_tilted = np.array(sim.config.world.arm.initial_positions_rad) + [0, 0, 0, 0.1, 0, 0, 0]
        sim.set_joint_command(q_tilted)
        for _ in range(100):
            frame = sim.step_frame()
        moved = frame.truth.position_m
        t = sim.time_s
        sim.reset_to_start()
        q, qd = sim.world.joint_state()
        # straight from pybullet, not through the product's ground truth
        linear, angular = sim.world.sim.getBaseVelocity(sim.world.bottle)
        after = [sim.step_frame() for _ in range(12)]  # 40 ms: before a fresh world's push
    finally:
        sim.close()
    fresh = make_sim(times_s=[0.05], impulses_n_s=[0.05])
    try:
        reference = [fresh.step_frame() for _ in range(12)]
    finally:
        fresh.close()
    assert abs(moved - 0.13) > 0.01
    assert q == pytest.approx(sim.config.world.arm.initial_positions_rad, abs=1e-12)
    assert not qd.any()
    assert linear == (0.0, 0.0, 0.0) and angular == (0.0, 0.0, 0.0)  # rolling speed and spin
    assert after[0].truth.position_m == pytest.approx(0.13, abs=1e-3)
    assert sim.time_s == pytest.approx(t + 12 * sim.frame_period_s)
    # settles alike: a bottle put back 0.5 mm off or 1 mm high, or an arm still driven to the
    # tilt, is off by more than these within 40 ms
    for a, r in zip(after, reference):
        assert a.truth.position_m == pytest.approx(r.truth.position_m, abs=1e-6)
        assert a.truth.velocity_m_s == pytest.approx(r.truth.velocity_m_s, abs=1e-4)
        assert a.truth.gap_m == pytest.approx(r.truth.gap_m, abs=1e-6)
        assert a.joint_positions == pytest.approx(r.joint_positions, abs=1e-9)


def test_after_a_reset_the_skin_reads_the_frames_of_a_fresh_world():
    """The frames after ``reset_to_start`` are those of a freshly built world with the same
    seed and configuration (noise-free skin: no random stream to be at another point)."""
    sim = make_sim(times_s=[0.05], impulses_n_s=[0.05])
    try:
        sim.set_joint_command(np.array(sim.config.world.arm.initial_positions_rad)
                              + [0, 0, 0, 0.1, 0, 0, 0])
        for _ in range(100):
            sim.step_frame()
        sim.reset_to_start()
        after = [sim.step_frame().frame.forces_n for _ in range(12)]
    finally:
        sim.close()
    fresh = make_sim(times_s=[0.05], impulses_n_s=[0.05])
    try:
        reference = [fresh.step_frame().frame.forces_n for _ in range(12)]
    finally:
        fresh.close()
    # to the bit: the reset makes the bottle anew, as the fresh world does (a body moved back
    # kept pybullet's old contact points: 5 % more force for 20 frames and more)
    assert np.array_equal(np.array(after), np.array(reference))
