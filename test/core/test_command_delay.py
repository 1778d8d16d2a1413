"""The lockstep command delay (sim_bridge.command_delay) and its effect through the world."""
import numpy as np
import pytest

from sim_bridge.bottle.simulation import BottleSimulation, BottleSimulationConfig
from sim_bridge.command_delay import CommandDelayConfig, DelayedCommands
from tactile_servo.core.config import ConfigError


def test_a_command_acts_from_the_first_step_at_or_after_its_stamp_plus_the_delay():
    d = DelayedCommands(CommandDelayConfig(delay_s=0.004, delay_p99_s=0.0), seed=1)  # fixed
    assert d.push(1.0, np.array([1.0])) == pytest.approx(1.004)
    d.push(1.001, np.array([2.0]))
    assert d.due(1.0035) == []
    assert [q[0] for q in d.due(1.004)] == [1.0]
    assert [q[0] for q in d.due(1.006)] == [2.0]


def test_drawn_delays_have_the_median_and_99th_percentile_asked_and_stay_in_order():
    d = DelayedCommands(CommandDelayConfig(delay_s=0.003, delay_p99_s=0.012), seed=2)
    delays = np.array([d.delay() for _ in range(20000)])
    assert np.median(delays) == pytest.approx(0.003, rel=0.03)
    assert np.percentile(delays, 99) == pytest.approx(0.012, rel=0.08)
    again = DelayedCommands(CommandDelayConfig(delay_s=0.003, delay_p99_s=0.012), seed=2)
    assert again.delay() == delays[0]  # seeded
    dues = [d.push(0.001 * k, np.zeros(1)) for k in range(200)]
    assert np.all(np.diff(dues) >= 0.0)  # a later command never acts before an earlier one


def test_a_p99_below_the_median_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match="delay_p99_s"):
        CommandDelayConfig(delay_s=0.005, delay_p99_s=0.002).check()


# -- the queue inside the bottle world: BottleSimulation.set_joint_command with a stamp ---------

ELBOW = 3  # the joint the commands below move (initial 0.7 rad)


class Recorded:
    """A bottle world (default command delay: drawn, median 4.3 ms) whose physics world's
    set_joint_command is watched: the sim time and target of every command the motors got, and
    the start time and joint state before every physics step."""

    def __init__(self, seed=1, **delay):
        cfg = BottleSimulationConfig(seed=seed)
        for k, v in delay.items():
            setattr(cfg.command_delay, k, v)
        cfg.skin = cfg.skin.noise_free()  # the read-out plays no part here
        self.sim = BottleSimulation(cfg)
        self.applied: list[tuple[float, np.ndarray]] = []
        world = self.sim.world
        original = world.set_joint_command

        def watched(q):
            self.applied.append((world.time_s, np.array(q, dtype=float)))
            original(q)

        world.set_joint_command = watched
        self.steps: list[float] = []
        self.joints: list[np.ndarray] = []
        self.q0 = np.array(cfg.world.arm.initial_positions_rad)

    def command(self, elbow, stamp_s):
        q = self.q0.copy()
        q[ELBOW] = elbow
        self.sim.set_joint_command(q, stamp_s)

    def frames(self, n):
        def before(t):
            self.steps.append(t)
            self.joints.append(self.sim.world.joint_state()[0])
        for _ in range(n):
            self.sim.step_frame(before)

    def first_step_from(self, t):
        """Start time of the first physics step at or after ``t`` (the queue's own 1e-12)."""
        return next(s for s in self.steps if s >= t - 1e-12)

    def close(self):
        self.sim.close()


def expected_dues(seed, stamps, **delay):
    """The due times a twin queue with the same seed gives (the world's queue is seeded from
    the simulation's seed)."""
    twin = DelayedCommands(CommandDelayConfig(**{**vars(CommandDelayConfig()), **delay}), seed)
    return [twin.push(s, np.zeros(1)) for s in stamps]


def test_in_the_world_a_stamped_command_acts_at_the_first_physics_step_after_its_delay():
    """Default (drawn) delay: the motors get the command at the first physics step starting at
    or after stamp + delay, not one step earlier; until then the arm moves exactly as in a twin
    world that never got it (lockstep PyBullet is deterministic), after it, not."""
    stamp = 1 / 300  # the second frame's scan start, as the features would stamp it
    due = expected_dues(1, [stamp])[0]
    assert 0.003 < due - stamp < 0.008  # the default delay, about 4.3 ms
    run, twin = Recorded(), Recorded()
    run.frames(1)
    twin.frames(1)
    run.command(0.75, stamp)
    assert run.sim.world.q_cmd[ELBOW] == 0.7  # queued, not applied on arrival
    run.frames(6)
    twin.frames(6)
    acted = [(t, q) for t, q in run.applied if q[ELBOW] == 0.75]
    assert len(acted) == 1
    t_act = acted[0][0]
    assert t_act == run.first_step_from(due)
    assert t_act - run.sim.world.dt < due  # not a step later either
    k = run.steps.index(t_act)
    # joint states before each step: equal up to (and at) the step the command first acts in
    assert all(np.array_equal(a, b) for a, b in zip(run.joints[:k + 1], twin.joints[:k + 1]))
    assert run.joints[k + 1][ELBOW] > twin.joints[k + 1][ELBOW]  # moving towards 0.75
    run.close()
    twin.close()


def test_queued_commands_act_in_their_order_and_two_due_in_one_step_leave_the_later():
    """Three stamped commands (fixed 4 ms delay): each acts at the first step at or after its
    due time, oldest first; the first two fall due within one physics step, so both are applied
    before it, in order, and the motors hold the second."""
    run = Recorded(delay_s=0.004, delay_p99_s=0.0)
    stamps = [0.0, 0.0001, 0.010]
    for stamp, elbow in zip(stamps, (0.71, 0.72, 0.73)):
        run.command(elbow, stamp)
    run.frames(6)
    got = [(t, round(q[ELBOW], 6)) for t, q in run.applied]
    dues = [s + 0.004 for s in stamps]
    assert got == [(run.first_step_from(dues[0]), 0.71), (run.first_step_from(dues[1]), 0.72),
                   (run.first_step_from(dues[2]), 0.73)]
    assert got[0][0] == got[1][0] < got[2][0]  # 4.0 and 4.1 ms: the step at 4.17 ms
    assert run.sim.world.q_cmd[ELBOW] == 0.73
    run.close()


def test_a_command_stamped_long_ago_acts_at_the_next_physics_step():
    """Its due time has passed when it arrives: it acts from the next step, not never."""
    run = Recorded()
    run.frames(15)  # 50 ms
    now = run.sim.time_s
    run.command(0.75, 0.0)
    run.frames(1)
    assert [(t, q[ELBOW]) for t, q in run.applied] == [(run.first_step_from(now), 0.75)]
    assert run.first_step_from(now) == pytest.approx(now, abs=1e-12)
    run.close()


def test_a_reset_drops_the_queued_commands_and_a_later_command_is_not_held_behind_them():
    """A command still waiting when the world is reset never acts after it (it answered the
    world's past); a command stamped after the reset acts at its own due time, not after the
    dropped one's (FIFO order restarts)."""
    run = Recorded(delay_s=0.004, delay_p99_s=0.0)
    run.frames(3)  # 10 ms
    run.command(0.75, 0.0095)  # due at 13.5 ms
    run.command(0.60, 0.200)  # due at 204 ms: would hold back anything pushed after it
    run.sim.reset_to_start()
    before = len(run.applied)  # the reset's own command: the initial posture
    assert np.array_equal(run.applied[-1][1], run.q0)
    run.frames(3)  # to 20 ms: past the first dropped command's due time
    assert len(run.applied) == before  # nothing acted
    assert run.sim.world.q_cmd[ELBOW] == 0.7
    stamp = run.sim.time_s
    run.command(0.72, stamp)
    run.frames(2)
    after = [(t, round(q[ELBOW], 6)) for t, q in run.applied[before:]]
    assert after == [(run.first_step_from(stamp + 0.004), 0.72)]
    run.frames(60)  # to 0.23 s: past the second dropped command's due time
    assert len(run.applied) == before + 1 and run.sim.world.q_cmd[ELBOW] == 0.72
    run.close()
