"""The two-dimensional servo (the ball beyond paper 000): its world, features, controllers, IK,
pushes and metrics, each alone (no ROS)."""
import math

import numpy as np
import pytest

from sim_bridge.ball.simulation import BallSimulation, BallSimulationConfig
from sim_bridge.ball.world import BallWorld, BallWorldConfig
from tactile_servo.core.ball.ddmpc_servo import BallDdmpcServo, BallDdmpcServoConfig
from tactile_servo.core.ball.metrics import compute_ball_metrics
from tactile_servo.core.ball.pid import BallPidConfig, BallPidServo
from tactile_servo.core.bottle.ddmpc import Dataset, DatasetError
from tactile_servo.core.bottle.feature_pipeline import FeaturePipeline
from tactile_servo.core.bottle.features import ContactExtractor, FeatureConfig, TactileFeatures
from tactile_servo.core.bottle.forearm_ik import ForearmCommander, ForearmCommanderConfig, IkError
from tactile_servo.core.bottle.servo import FeatureGate, FeatureSample, TiltController
from tactile_servo.core.bottle.velocity import VelocityFilterConfig
from tactile_servo.core.errors import InputError
from tactile_servo.spec.scenarios import load_scenario_set
from tactile_servo.paths import resolve_config_path


def world(**pushes) -> BallWorld:
    cfg = BallWorldConfig()
    cfg.physics.rate_hz = 1000.0
    for k, v in pushes.items():
        setattr(cfg.disturbance, k, v)
    return BallWorld(cfg)


def test_the_ball_rests_on_the_level_forearm_and_a_push_moves_it_the_way_it_points():
    w = world(times_s=[0.1, 0.1], impulses_x_n_s=[0.0, 0.0], impulses_y_n_s=[0.0, 0.0])
    for _ in range(300):
        w.step()
    t = w.ground_truth()
    assert abs(t.position_m - 0.13) < 1e-4 and abs(t.lateral_m) < 1e-4 and abs(t.gap_m) < 1e-3
    for push, axis in (((0.004, 0.0), 0), ((0.0, -0.004), 1)):
        w = world(times_s=[0.1], impulses_x_n_s=[push[0]], impulses_y_n_s=[push[1]])
        for _ in range(300):
            w.step()
        t = w.ground_truth()
        moved = np.array([t.position_m - 0.13, t.lateral_m])
        v = np.array([t.velocity_m_s, t.lateral_velocity_m_s])
        sign = math.copysign(1.0, push[axis])
        # 0.004 N s on the default 0.3 kg ball: (5/7) J / m = 9.5 mm/s, rolling
        assert sign * moved[axis] > 0.001 and 0.007 < sign * v[axis] < 0.012
        assert abs(moved[1 - axis]) < 0.1 * abs(moved[axis])  # and not the other


def test_a_ball_pushed_across_rolls_off_the_edge_and_the_metrics_see_the_fall():
    w = world(times_s=[0.05], impulses_x_n_s=[0.0], impulses_y_n_s=[0.05])
    t, c, lat, gap = [], [], [], []
    for _ in range(1500):
        w.step()
        g = w.ground_truth()
        t.append(g.stamp_s), c.append(g.position_m), lat.append(g.lateral_m), gap.append(g.gap_m)
    assert max(lat) > 0.04 and min(gap) < -0.01  # off the +y edge, below the skin plane
    m = compute_ball_metrics(controller="x", seed=0, t=t, c_true=c, l_true=lat, gap=gap,
                             t_cmd=[0.0, 1.0], alpha=[0.0, 0.0], roll=[0.0, 0.0],
                             reference_m=0.13, reference_lateral_m=0.0,
                             disturbance_times_s=[0.05], duration_s=1.5, wall_time_s=1.0)
    assert m.fell and 0.05 < m.time_on_skin_s < 1.0 and m.settling_time_s == [None]


def test_the_skin_reads_the_ball_in_two_coordinates_with_both_velocities():
    """Through the emulated skin (noise-free), eq. (1)-(3) in two coordinates: the centre of
    pressure follows the true contact point and the velocities its rates."""
    cfg = BallSimulationConfig(seed=3)
    cfg.world.physics.rate_hz = 1000.0
    cfg.skin.scan.frame_rate_hz = 250.0
    cfg.skin = cfg.skin.noise_free()
    cfg.world.disturbance.times_s = [0.3]
    cfg.world.disturbance.impulses_x_n_s = [0.003]
    cfg.world.disturbance.impulses_y_n_s = [0.002]
    sim = BallSimulation(cfg)
    cal = sim.calibration
    extractor = ContactExtractor(cal, FeatureConfig(), sim.skin.sample_offsets_s)
    velocity = VelocityFilterConfig(kind="fir", fir_order=31, nominal_rate_hz=250.0)
    two = FeaturePipeline(extractor, velocity, dimensions=2)
    one = FeaturePipeline(ContactExtractor(cal, FeatureConfig(), sim.skin.sample_offsets_s),
                          velocity)
    errors, rates = [], []
    for k in range(200):
        r = sim.step_frame()
        image = cal.layout.to_image(r.frame.forces_n)
        f = two.update(r.frame.stamp_s, image)
        g = one.update(r.frame.stamp_s, image)
        assert g.lateral_velocity_m_s == 0.0 and g.lateral_m == f.lateral_m
        if k > 120:  # rolling steadily, the filters settled
            errors.append((f.position_m - r.truth.position_m, f.lateral_m - r.truth.lateral_m))
            rates.append((f.velocity_m_s, f.lateral_velocity_m_s,
                          r.truth.velocity_m_s, r.truth.lateral_velocity_m_s))
    errors, rates = np.abs(np.array(errors)), np.array(rates)
    assert errors.max() < 0.002  # within 2 mm on both axes, while rolling
    assert np.median(rates[:, 3]) > 0.003  # it does roll across: (5/7) J / m = 4.8 mm/s
    assert np.abs(np.median(rates[:, 1]) / np.median(rates[:, 3]) - 1.0) < 0.2
    assert np.abs(np.median(rates[:, 0]) / np.median(rates[:, 2]) - 1.0) < 0.2


def features(stamp, c=0.13, lateral=0.0, v=0.0, vl=0.0, contact=True):
    return TactileFeatures(stamp, contact, c, lateral, v, lateral_velocity_m_s=vl)


def test_the_two_axis_pid_answers_each_error_with_its_own_angle_and_keeps_its_limits():
    cfg = BallPidConfig()
    cfg.along.ki = cfg.across.ki = 5.0
    controller = TiltController(BallPidServo(cfg), FeatureGate())
    a = controller.answer(features(0.0, c=0.14, lateral=0.0))
    assert a.alpha > 0.0 and a.roll == 0.0  # towards the wrist: wrist end up; nothing across
    b = controller.answer(features(0.004, c=0.13, lateral=-0.01))
    assert b.roll < 0.0  # towards -y: the -y edge up (negative roll)
    for k in range(2, 400):  # a huge error: both saturate, never beyond the limits
        out = controller.answer(features(0.004 * k, c=0.25, lateral=0.09))
        assert abs(out.alpha) <= cfg.along.limit_rad and abs(out.roll) <= cfg.across.limit_rad
        assert abs(out.roll_rate_rad_s) <= cfg.across.rate_limit_rad_s + 1e-9
    assert out.roll == pytest.approx(cfg.across.limit_rad)
    bad = controller.answer(features(2.0, lateral=math.nan))
    assert bad.rejected.field == "pose.pose.position.y" and bad.roll == out.roll
    bad = controller.answer(features(2.1, vl=math.inf))
    assert bad.rejected.field == "twist.twist.linear.y"


def test_the_two_axis_excitation_differs_per_axis():
    cfg = BallPidConfig()
    cfg.along.kp = cfg.across.kp = cfg.along.kd = cfg.across.kd = 0.0
    cfg.excitation_along.amplitude_rad = cfg.excitation_across.amplitude_rad = 0.01
    cfg.excitation_across.seed = 8
    servo = BallPidServo(cfg)
    out = [servo.update(FeatureSample(features(0.004 * k), 0.004)) for k in range(500)]
    pitch, roll = np.array([o.alpha for o in out]), np.array([o.roll for o in out])
    assert np.abs(pitch).max() == pytest.approx(0.01) and np.abs(roll).max() == pytest.approx(0.01)
    assert abs(np.corrcoef(pitch, roll)[0, 1]) < 0.5


def two_input_data(rng, N=500):
    u = rng.uniform(-0.02, 0.02, (N, 2))
    y = np.zeros((N, 4))
    x = np.zeros(4)
    for k in range(N):  # two decoupled double integrators, sampled at 250 Hz
        # tilting up rolls the ball back: the acceleration is -(5/7) g u
        x = x + 0.004 * np.array([x[1], -7.0 * u[k, 0], x[3], -7.0 * u[k, 1]])
        y[k] = x + rng.normal(0, 1e-5, 4)
    return Dataset(u, y, 250.0, 4, 3e-5, "test")


def test_the_ball_ddmpc_needs_two_inputs_and_four_outputs():
    rng = np.random.default_rng(1)
    data = two_input_data(rng)
    with pytest.raises(DatasetError, match="2 inputs .* 4 outputs, the dataset has 1 and 4"):
        BallDdmpcServo(Dataset(data.u[:, :1], data.y, 250.0, 4, 3e-5), BallDdmpcServoConfig())


def test_the_ball_ddmpc_commands_both_angles_within_limits_and_rests_without_contact():
    rng = np.random.default_rng(2)
    cfg = BallDdmpcServoConfig()
    cfg.ddmpc.horizon, cfg.ddmpc.data_length, cfg.ddmpc.enforce_time_budget = 20, 400, False
    servo = BallDdmpcServo(two_input_data(rng), cfg)
    controller = TiltController(servo, FeatureGate())
    steps = 0
    for k in range(40):
        a = controller.answer(features(0.004 * k, c=0.14, lateral=-0.01))
        steps += a.status is not None
        assert abs(a.alpha) <= cfg.ddmpc.u_max_rad and abs(a.roll) <= cfg.ddmpc.u_max_rad
        assert abs(a.roll_rate_rad_s) * 0.004 <= cfg.ddmpc.du_max_rad + 1e-12
    assert steps == 40 - servo.n + 1 and a.alpha > 0.0 and a.roll < 0.0  # both act
    last = (a.alpha, a.roll)
    a = controller.answer(features(0.16, contact=False))
    du = cfg.ddmpc.du_max_rad
    assert (a.alpha, a.roll) == pytest.approx((last[0] - du, last[1] + du))  # back to rest


def test_the_ik_rolls_the_forearm_and_refuses_a_roll_beyond_its_limit():
    commander = ForearmCommander(ForearmCommanderConfig())
    for k in range(300):
        q = commander.command(0.05, 0.004 * k, -0.1)
    assert commander.ik.tilt(q) == pytest.approx(0.05, abs=1e-6)
    assert commander.ik.roll(q) == pytest.approx(-0.1, abs=1e-6)
    answer = commander.answer(0.05, 1.3, 0.5)
    assert answer.rejected.field == "position[1]" and np.array_equal(answer.positions, q)
    with pytest.raises(IkError, match="roll nan"):
        commander.command(0.0, 1.4, math.nan)


def test_pushes_in_the_plane_point_three_ways_and_the_sets_are_disjoint():
    train = load_scenario_set(resolve_config_path("scenarios/ball_train.yaml"))
    evaluation = load_scenario_set(resolve_config_path("scenarios/ball_eval.yaml"))
    assert train.sim_seeds[1] < evaluation.sim_seeds[0]
    for scenario in train.scenarios(20):
        v = scenario.values
        x = np.array(v["ball_sim.sim.world.disturbance.impulses_x_n_s"])
        y = np.array(v["ball_sim.sim.world.disturbance.impulses_y_n_s"])
        assert len(v["ball_sim.sim.world.disturbance.times_s"]) == len(x) == len(y) == 3
        size = np.hypot(x, y)
        assert np.all((size > 0.002 - 1e-6) & (size < 0.006 + 1e-6))
        angles = np.sort(np.arctan2(y, x))
        gaps = np.diff(np.r_[angles, angles[0] + 2 * np.pi])
        assert gaps.min() > np.pi / 3  # a third of the circle, give or take a quarter of it
    # any scenario can be drawn again on its own: a freshly loaded set, asked for scenario 7
    # first, gives what the set gave as the 8th of 20; its neighbours differ
    again = load_scenario_set(resolve_config_path("scenarios/ball_train.yaml")).scenario(7)
    assert again == train.scenarios(20)[7]
    assert again != train.scenario(8) and again.values != train.scenario(6).values
    # drawn from SeedSequence([set seed, index]), the simulation seed first (the file's format)
    rng = np.random.default_rng(np.random.SeedSequence([train.seed, 7]))
    assert again.sim_seed == int(rng.integers(train.sim_seeds[0], train.sim_seeds[1] + 1))


def test_a_tilt_message_carries_one_or_two_angles():
    from builtin_interfaces.msg import Time

    from tactile_servo.ros.codecs import read_tilt_message, tilt_message

    assert read_tilt_message(tilt_message(Time(sec=1), 0.1, 0.0)) == (0.1, None, 1.0)
    assert read_tilt_message(tilt_message(Time(sec=2), 0.1, 0.0, -0.2, 0.5)) == (0.1, -0.2, 2.0)
    msg = tilt_message(Time(sec=2), 0.1, 0.0, -0.2)
    msg.name = ["forearm_tilt", "elbow"]
    with pytest.raises(InputError, match="forearm_roll_tilt"):
        read_tilt_message(msg)


def test_two_input_pairs_take_pitch_and_roll_before_each_output_in_two_coordinates():
    from tactile_servo.analysis.ddmpc_dataset import DatasetSpec, pairs_from_series

    stamps = np.arange(20) / 250
    position, lateral = 0.13 + np.arange(20) * 1e-3, 0.002 - np.arange(20) * 1e-4
    velocity, lateral_velocity = np.arange(20) * 1e-2, -np.arange(20) * 1e-3
    command = np.column_stack([np.arange(20) * 0.01, -np.arange(20) * 0.02])
    spec = DatasetSpec(sample_every=1, outputs=4, reference_m=0.13, inputs=2,
                       reference_lateral_m=0.002)
    u, y, t = pairs_from_series(stamps, position, velocity, np.ones(20, bool), command, spec,
                                lateral, lateral_velocity)
    assert u.shape == (19, 2) and y.shape == (19, 4) and np.allclose(t, stamps[1:])
    assert np.allclose(u, command[:-1])  # the commands in force before each output
    assert np.allclose(y[:, 0], np.arange(1, 20) * 1e-3)
    assert np.allclose(y[:, 2], -np.arange(1, 20) * 1e-4)
    assert np.allclose(y[:, 3], lateral_velocity[1:])


def test_the_bench_solves_the_balls_qp_as_the_references_do():
    """``bench ddmpc --case ball``'s smoke test: the shipped two-input controller's QP (m = 2,
    p = 4, L = 50, N = 200) by DAQP and by OSQP, both at the polished reference's first
    input."""
    from tactile_servo.bench.ddmpc import CASES, measure

    dataset, sizes, _, experiment = CASES["ball"]
    rows = measure(dataset, [(200, 50)], steps=12, solvers=("daqp", "osqp"),
                   reference_every=4, experiment=experiment, polished=True)
    assert sizes == "200x50" and {r["solver"] for r in rows} == {"daqp", "osqp"}
    for r in rows:
        assert (r["m"], r["p"], r["N"], r["L"]) == (2, 4, 200, 50)
        assert r["failures"] == 0 and r["max_abs_du0"] < 1e-5, r
