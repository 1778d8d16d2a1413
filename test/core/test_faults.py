"""Injected faults and what the core does about them (no ROS): the simulator's schedule, the
features' dead-tactel finder, the servos' input-gap rule (the DDMPC's forced solver faults: test_ddmpc_servo), the
runner's process-fault entries and the metrics of a run with a lift."""
import numpy as np
import pytest

from sim_bridge.bottle.simulation import BottleSimulation, BottleSimulationConfig
from sim_bridge.faults import FaultConfig, FaultSchedule
from tactile_servo.core.bottle.dead_tactels import DeadTactelMonitor
from tactile_servo.core.bottle.features import ContactExtractor, FeatureConfig, TactileFeatures
from tactile_servo.core.bottle.metrics import compute_metrics
from tactile_servo.core.bottle.pid import PidConfig, PidServo, PidServoConfig
from tactile_servo.core.bottle.servo import FeatureGate, update_servo
from tactile_servo.core.config import ConfigError
from tactile_servo.core.skin_layout import SkinCalibration, SkinLayout
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.experiment import ProcessFault


def sim_with(seed=1, **faults):
    cfg = BottleSimulationConfig(seed=seed)
    for k, v in faults.items():
        setattr(cfg.faults, k, v)
    return BottleSimulation(cfg)


# -- the schedule -------------------------------------------------------------------------------
def test_schedule_reports_each_edge_once_in_time_order():
    s = FaultSchedule(FaultConfig(skin_pause_at_s=[0.5, 0.1], skin_pause_s=0.1,
                                  tactels_die_at_s=[0.3]))
    seen = []
    for k in range(100):
        seen += [(round(e.time_s, 6), e.kind, e.edge) for e in s.advance(k * 0.01)]
    assert seen == [(0.1, "skin_pause", "start"), (0.2, "skin_pause", "end"),
                    (0.3, "tactels_die", "start"), (0.5, "skin_pause", "start"),
                    (0.6, "skin_pause", "end")]
    assert s.deaths_due == 1 and not s.active


def test_overlapping_faults_of_one_kind_are_refused_naming_the_parameter():
    with pytest.raises(ConfigError, match="skin_pause_at_s"):
        FaultSchedule(FaultConfig(skin_pause_at_s=[1.0, 1.05], skin_pause_s=0.1))


# -- the simulator --------------------------------------------------------------------------------
def test_a_skin_pause_swallows_the_frames_of_its_window_and_only_those():
    sim = sim_with(skin_pause_at_s=[0.1], skin_pause_s=0.1)
    try:
        delivered = [(round(sim.time_s, 6), sim.step_frame().delivered) for _ in range(90)]
    finally:
        sim.close()
    missing = [t for t, ok in delivered if not ok]  # t: end of the frame's scan
    assert len(missing) == 30  # 100 ms at 300 Hz
    assert min(missing) == pytest.approx(0.1, abs=1e-6)
    assert max(missing) == pytest.approx(0.2 - 1 / 300, abs=1e-6)


def test_a_noise_burst_adds_noise_in_its_window_and_leaves_the_noise_after_it_unchanged():
    plain, burst = sim_with(), sim_with(noise_burst_at_s=[0.1], noise_burst_s=0.05)
    try:
        frames = [(plain.step_frame().frame.forces_n, burst.step_frame().frame.forces_n)
                  for _ in range(90)]
    finally:
        plain.close(), burst.close()
    differ = [k for k, (a, b) in enumerate(frames) if not np.array_equal(a, b)]
    assert differ == list(range(30, 45))  # frames starting in [0.1, 0.15) s
    a, b = frames[35]
    above = lambda f: np.count_nonzero(f > 0.02)  # the features' threshold
    assert above(b) > above(a) + 30


def test_dying_tactels_are_the_most_loaded_and_read_zero_from_then_on():
    sim = sim_with(tactels_die_at_s=[0.1], tactels_die_count=4)
    try:
        for _ in range(29):
            before = sim.step_frame().frame.forces_n
        for _ in range(3):
            after = sim.step_frame().frame.forces_n
        died = np.flatnonzero(sim.skin.dead & ~sim.calibration.dead)
    finally:
        sim.close()
    assert len(died) == 4
    assert set(died) <= set(np.argsort(-before)[:8])  # among the most loaded just before
    assert np.all(after[died] == 0.0) and np.all(before[died] > 0.1)


def test_a_lift_takes_the_bottle_off_and_puts_it_back_where_it_was():
    sim = sim_with(lift_at_s=[0.2], lift_s=0.2, lift_height_m=0.03)
    # without the foam's creep, whose slowly released share would read as load for a while
    # after the lift (test_skin_model checks the creep itself)
    sim.skin.config.readout.creep_fraction = 0.0
    try:
        for _ in range(60):
            r = sim.step_frame()
        c_before, loaded = r.truth.position_m, r.frame.forces_n.sum()
        gaps, forces = [], []
        for _ in range(60):  # the lift
            r = sim.step_frame()
            gaps.append(r.truth.gap_m)
            forces.append(r.frame.forces_n.sum())
        for _ in range(90):  # 0.3 s to land
            r = sim.step_frame()
    finally:
        sim.close()
    assert min(gaps[2:]) > 0.025 and max(forces[2:]) < 0.3 * loaded  # only read-out noise
    assert abs(r.truth.gap_m) < 0.002 and r.frame.forces_n.sum() > 0.8 * loaded
    assert r.truth.position_m == pytest.approx(c_before, abs=0.005)


# -- the features ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def calibration():
    layout = SkinLayout.load(resolve_config_path("skin/forearm_layout.yaml"))
    return SkinCalibration.load(resolve_config_path("skin/forearm_calibration.csv"), layout)


def line_image(calibration, x0, sigma=0.003, peak=0.4):
    """A contact line across the skin at x0: each tactel's load by its distance from it."""
    xy = calibration.xy
    f = peak * np.exp(-0.5 * ((xy[:, 0] - x0) / sigma) ** 2)
    f[calibration.dead] = 0.0
    return calibration.layout.to_image(f).astype(np.float32), f


def test_a_dead_row_segment_under_the_contact_line_is_found_and_read_from_its_neighbours(
        calibration):
    config = FeatureConfig(dead_detect_checks=3, dead_detect_every=1)
    extractor = ContactExtractor(calibration, config, np.zeros(calibration.layout.count))
    monitor = DeadTactelMonitor(extractor, config)
    rows, cols = calibration.layout.cell_index
    peak_row = 19
    # 1 mm off a row of tactels: both neighbouring rows carry load (and the hole biases c)
    x0 = calibration.xy[rows == peak_row, 0].mean() + 0.001
    image, f = line_image(calibration, x0)
    truth = extractor.extract(0.0, image).position_m
    dead = np.flatnonzero((rows == peak_row) & ~calibration.dead)[:5]
    broken = image.copy()
    broken[rows[dead], cols[dead]] = 0.0
    biased = extractor.extract(0.0, broken).position_m
    found = [monitor.observe(broken) for _ in range(3)]
    assert [len(x) for x in found] == [0, 0, 5]
    assert sorted(map(tuple, found[-1])) == sorted(zip(rows[dead], cols[dead]))
    repaired = extractor.extract(0.0, broken).position_m
    assert abs(repaired - truth) < 0.8 * abs(biased - truth)  # 0.15 -> 0.09 mm here


def test_a_live_contact_is_never_taken_for_dead_tactels(calibration):
    config = FeatureConfig(dead_detect_checks=1, dead_detect_every=1)
    extractor = ContactExtractor(calibration, config, np.zeros(calibration.layout.count))
    monitor = DeadTactelMonitor(extractor, config)
    for x0 in np.linspace(0.05, 0.22, 60):
        assert len(monitor.observe(line_image(calibration, x0)[0])) == 0


# -- the servos -----------------------------------------------------------------------------------
def test_a_sample_after_a_gap_interrupts_the_servo_and_keeps_its_command():
    """The sample after a gap interrupts the servo once, before it answers: the history is
    dropped (the first-sample rule again) and the command before the gap is where it starts
    from. The sample after the gap is chosen so that the PD part there equals the held
    command: kept, the answer is that command; a servo that kept its history, or started
    again from rest, answers something else."""
    cfg = PidConfig()
    gate = FeatureGate(max_gap_s=0.05)
    servo = PidServo(cfg, PidServoConfig())
    t = 0.0
    # a ramp from 10 mm off: the first step is rate-limited, so the held command is not the
    # PD of the last sample (the increments carry that offset) and is several steps from rest
    for k in range(30):
        t += 1 / 300
        out = update_servo(servo, gate.admit(TactileFeatures(t, True, 0.14 + 0.001 * k, 0.0,
                                                             0.0)))
    held = out.alpha
    assert held > 2 * cfg.alpha_rate_limit_rad_s / 300
    c = 0.14
    velocity = (held - cfg.kp * (c - cfg.reference_m)) / cfg.kd  # kp e + kd c_dot = held
    sample = gate.admit(TactileFeatures(t + 0.1, True, c, 0.0, velocity))
    assert sample.after_gap and gate.gaps == 1
    calls = []
    real_interrupt = servo.interrupt

    def spied_interrupt():  # the real one runs; we note the state it leaves
        real_interrupt()
        calls.append((servo.alpha, servo.pid._prev))

    servo.interrupt = spied_interrupt
    after = update_servo(servo, sample)
    assert calls == [(held, None)]  # once, before the answer: command kept, history dropped
    assert after.sampled and after.alpha == pytest.approx(held, abs=1e-12)
    assert servo.pid._prev == pytest.approx((c - cfg.reference_m, velocity))  # history restarts
    assert not gate.admit(TactileFeatures(t + 0.1 + 1 / 300, True, 0.14, 0.0, 0.0)).after_gap


def test_pid_interrupt_restarts_the_increments_from_the_held_command():
    servo = PidServo(PidConfig(ki=0.0), PidServoConfig())
    t = 0.0
    for c in np.linspace(0.13, 0.14, 20):
        t += 1 / 300
        servo.update(FeatureGate().admit(TactileFeatures(t, True, c, 0.0, 0.0)))
    alpha = servo.alpha
    servo.interrupt()
    assert servo.alpha == alpha and servo.pid._prev is None


# -- the runner and the metrics -------------------------------------------------------------------
@pytest.mark.parametrize("entry,expected", [
    ("ddmpc_controller@6.0+1.5", ProcessFault("ddmpc_controller", 6.0, 1.5)),
    ("bag_recorder@10", ProcessFault("bag_recorder", 10.0, None))])
def test_process_fault_entries(entry, expected):
    nodes = ["bottle_sim", "ddmpc_controller", "bag_recorder"]
    assert ProcessFault.parse(entry, nodes, "bottle_sim") == expected


@pytest.mark.parametrize("entry", ["bottle_sim@1", "nobody@1", "ddmpc_controller",
                                   "ddmpc_controller@x", "ddmpc_controller@1+-2"])
def test_bad_process_fault_entries_are_refused(entry):
    with pytest.raises(ConfigError, match="process_faults"):
        ProcessFault.parse(entry, ["bottle_sim", "ddmpc_controller"], "bottle_sim")


def test_a_lift_window_is_neither_a_fall_nor_an_error():
    t = np.arange(0, 4, 0.01)
    gap = np.where((t >= 1.0) & (t < 1.5), 0.03, 0.0)
    c = np.where((t >= 1.0) & (t < 1.8), 0.2, 0.13)  # off the reference while lifted and landing
    common = dict(controller="x", seed=1, t=t, c_true=c, gap=gap, t_cmd=t, alpha=0 * t,
                  reference_m=0.13, disturbance_times_s=[], duration_s=4.0, wall_time_s=1.0)
    plain = compute_metrics(**common)
    excused = compute_metrics(**common, excused_windows_s=[(1.0, 1.8)])
    assert plain.bottle_fell and not excused.bottle_fell
    assert excused.rms_position_error_m == 0.0


def test_the_runner_calls_a_run_stuck_once_sim_time_stands_still_for_the_stall_timeout(
        monkeypatch):
    """The runner's stall watch: sim time that moves keeps it quiet however slowly it moves;
    sim time that stands still for longer than ``experiment.stall_timeout_s`` of wall time is
    a stuck run (a node spinning at real-time priority once left a run waiting for good)."""
    from tactile_servo.run import graph

    now = [100.0]
    monkeypatch.setattr(graph.time, "monotonic", lambda: now[0])
    watch = graph._StallWatch(60.0)
    for k in range(10):  # slow but moving: a frame every 50 s of wall time
        now[0] += 50.0
        assert not watch.stalled(0.004 * k)
    last = 0.004 * 9
    now[0] += 59.0
    assert not watch.stalled(last)  # 59 s at the same sim time
    now[0] += 2.0
    assert watch.stalled(last)  # 61 s
    assert not watch.stalled(last + 0.004)  # moving again
