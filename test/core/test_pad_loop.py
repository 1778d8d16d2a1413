"""Paper 001 on the simulated pad, in process (no ROS): the pad's kinematics, the initial
Jacobian, the estimator against the pad's own finite-difference Jacobian, and a short teach run
followed by the servo with the updated and with the fixed Jacobian."""
import json

import numpy as np
import pytest

from tactile_servo.core.errors import InputError
from tactile_servo.core.pad.pad_ik import PadCommander, PadCommanderConfig, PadIk, PadIkConfig
from tactile_servo.core.pad.tactile_jacobian import (JacobianEstimator, JacobianEstimatorConfig,
                                                     JacobianFile)
from tactile_servo.core.robot import pad_urdf_path
from tactile_servo.paths import resolve_config_path
from tactile_servo.run import run


@pytest.fixture(scope="module")
def ik():
    return PadIk(pad_urdf_path(), PadIkConfig())


def test_the_pad_face_jacobian_matches_finite_differences(ik):
    q = np.array([0.03, -0.004, 0.12])
    J = ik.jacobian(q)
    h = 1e-7
    fd = np.column_stack([(ik.pose(q + h * e) - ik.pose(q - h * e)) / (2 * h) for e in np.eye(3)])
    assert J == pytest.approx(fd, abs=1e-6)
    assert J[0, 2] != 0.0  # the roll axis is above the face: rolling moves it along y


def test_the_commander_integrates_the_twist_and_stops_at_a_limit():
    c = PadCommander(PadCommanderConfig())
    with pytest.raises(InputError) as err:
        c.command(np.zeros(3), 0.0)
    assert err.value.field == "joint_states"
    c.start(np.array([0.0, 0.0, 0.0]))
    start = c.ik.pose(c.q)
    c.command(np.array([0.01, -0.005, 0.02]), 0.0)  # anchors the time only
    for k in range(1, 11):
        q = c.command(np.array([0.01, -0.005, 0.02]), 0.01 * k)
    assert c.ik.pose(q) - start == pytest.approx([0.001, -0.0005, 0.002], abs=1e-9)
    with pytest.raises(InputError) as err:
        c.command(np.array([0.0, np.nan, 0.0]), 0.2)
    assert err.value.field == "z"
    assert np.array_equal(c.q, q)  # the last valid command holds
    for k in range(200):  # down at 10 mm/s for 2 s: the z stage stops at its lower limit
        q = c.command(np.array([0.0, -0.01, 0.0]), 0.2 + 0.01 * (k + 1))
    assert q[1] == pytest.approx(c.ik.lower[1]) and np.all(q >= c.ik.lower - 1e-12)
    q_up = c.command(np.array([0.0, 0.01, 0.0]), 2.21 + 0.01)
    assert q_up[1] > q[1]  # no wind-up: the first command up moves up


def test_the_shipped_initial_jacobians_are_what_the_probe_run_gives():
    """config/jacobians/*.npz are reproducible: the probe procedure (eq. 13-20) on a seeded,
    deterministic world gives them again; the paper's y-only probes leave z and roll at 0."""
    from tactile_servo.tools.probe_jacobian import ProbeConfig, probe_jacobian

    for dofs in ("all", "y"):
        shipped = JacobianFile.load(resolve_config_path(f"jacobians/start_region_{dofs}.npz"))
        fresh = probe_jacobian(ProbeConfig(dofs=dofs))
        assert shipped.dofs == fresh.dofs == dofs
        assert fresh.J == pytest.approx(shipped.J, rel=1e-9, abs=1e-9)
        assert np.linalg.norm(fresh.J[:, 0]) > 1e3  # kPa per metre along y
        assert (np.linalg.norm(fresh.J[:, 1:]) > 0) == (dofs == "all")


def _hold(sim, q, frames=30):
    """The pad held at joints ``q`` for ``frames`` frames; the last frame."""
    sim.set_joint_command(np.asarray(q, dtype=float))
    for _ in range(frames):
        frame = sim.step_frame()
    return frame


def test_the_shipped_initial_jacobians_are_the_pads_central_difference_at_the_start(ik):
    """config/jacobians/start_region_*.npz against the pad's own derivative at the starting
    region's pose: the images of the noise-free pad world at +-h along each DoF, differenced
    and divided by the face's measured pose change (all three moves together, so the roll the
    stage picks up on a y move is not counted as y)."""
    from sim_bridge.pad.simulation import PadSimulation, PadSimulationConfig

    cfg = PadSimulationConfig()
    cfg.pad = cfg.pad.noise_free()
    base = np.array([0.0, -0.008, 0.0])  # the teach run's start at depth (the probe's pose)
    # h: the probe's smallest moves; much smaller is not a derivative of this world (where
    # the roll stage settles depends on the way it came, by up to 5e-4 rad: at h / 10 the
    # columns scatter by 20-70 %)
    steps = np.array([5e-4, 3e-4, 1e-2])  # m, m, rad
    sim = PadSimulation(cfg)
    try:
        _hold(sim, [0.0, 0.0, 0.0], 20)  # above the object, then down onto it
        _hold(sim, base, 50)
        d_image, d_pose = [], []
        for k in range(3):
            plus = _hold(sim, base + steps * np.eye(3)[k])
            _hold(sim, base)
            minus = _hold(sim, base - steps * np.eye(3)[k])
            _hold(sim, base)
            d_image.append((plus.image_kpa - minus.image_kpa).astype(float).ravel())
            d_pose.append(ik.pose(plus.joint_positions) - ik.pose(minus.joint_positions))
    finally:
        sim.close()
    J_fd = np.linalg.solve(np.array(d_pose), np.array(d_image)).T  # d_image = d_pose J^T
    # 5 % per column: the probe's fit spans +-0.5 and +-1 mm along y, where the image bends
    # (central differences at +-0.5 and +-1 mm differ by 3 % along y), and reads noisy images
    # (0.02 kPa: 1-2 % per column over seeds); measured 3 %, 1 %, 3 %. One taken 0.5 mm deeper
    # or 1 mm further along is 25-50 % off, a unit slip (mm, Pa) far more.
    for dofs, columns in (("all", [0, 1, 2]), ("y", [0])):
        J = JacobianFile.load(resolve_config_path(f"jacobians/start_region_{dofs}.npz")).J
        error = (np.linalg.norm(J[:, columns] - J_fd[:, columns], axis=0)
                 / np.linalg.norm(J_fd[:, columns], axis=0))
        assert np.all(error < 0.05), (dofs, error)


def test_the_estimator_converges_to_the_pads_finite_difference_jacobian(ik):
    """Away from the start (60 mm along object 1, noise off) the initial Jacobian is ~100 %
    wrong; eq. (11)-(12) fed small random moves of the pad bring the estimate within 20 % of the
    pad's own central-difference Jacobian (each DoF's column within 50 %)."""
    from sim_bridge.pad.simulation import PadSimulation, PadSimulationConfig

    cfg = PadSimulationConfig()
    cfg.pad = cfg.pad.noise_free()
    cfg.world.initial_pose = [0.06, 0.0, 0.0]
    base = np.array([0.06, -0.008, 0.0])
    sim = PadSimulation(cfg)
    try:
        _hold(sim, base, 60)
        steps = np.array([2e-4, 1e-4, 4e-3])  # m, m, rad
        J_fd = np.zeros((40, 3))
        for k in range(3):
            plus = _hold(sim, base + steps * np.eye(3)[k])
            minus = _hold(sim, base - steps * np.eye(3)[k])
            J_fd[:, k] = ((plus.image_kpa - minus.image_kpa).astype(float).ravel()
                          / (ik.pose(plus.joint_positions)[k] - ik.pose(minus.joint_positions)[k]))
        J0 = JacobianFile.load(resolve_config_path("jacobians/start_region_all.npz")).J
        est = JacobianEstimator(J0, JacobianEstimatorConfig(rho=0.95))
        error = lambda J: np.linalg.norm(J - J_fd) / np.linalg.norm(J_fd)
        rng = np.random.default_rng(0)
        previous = _hold(sim, base)
        for _ in range(80):
            frame = _hold(sim, base + rng.uniform(-1, 1, 3) * steps, 10)
            est.update((frame.image_kpa - previous.image_kpa).astype(float).ravel(),
                       ik.pose(frame.joint_positions) - ik.pose(previous.joint_positions))
            previous = frame
    finally:
        sim.close()
    assert error(J0) > 0.8
    assert error(est.J) < 0.2, error(est.J)
    columns = np.linalg.norm(est.J - J_fd, axis=0) / np.linalg.norm(J_fd, axis=0)
    assert np.all(columns < 0.5), columns


SHORT_TEACH = ["pad_teacher.motion.length_m=0.03"]  # 300 steps


@pytest.fixture(scope="module")
def short_demonstration(tmp_path_factory):
    """The teach experiment over the first 30 mm of object 1 (300 steps), in process."""
    out = tmp_path_factory.mktemp("teach")
    m = run("config/experiments/jacobian_teach_object1.yaml", out, driver="in-process",
            duration_s=4.5, sets=SHORT_TEACH)
    return m, out / "demonstration.npz"


def test_a_teach_run_writes_a_demonstration(short_demonstration):
    from tactile_servo.core.pad.jacobian_servo import Demonstration

    metrics, path = short_demonstration
    demo = Demonstration.load(path, shape=(5, 8))
    assert demo.steps == metrics["teach_steps"] == metrics["demonstration"]["steps"] == 300
    assert demo.rate_hz == pytest.approx(100.0)
    # the taught poses are the stages' measured positions: 0.1 mm per step along y at depth
    assert np.diff(demo.taught_poses[50:, 0]) == pytest.approx(np.full(249, 1e-4), abs=2e-6)
    assert demo.taught_poses[:, 1] == pytest.approx(np.full(300, -0.008), abs=2e-4)
    assert demo.images.sum(axis=(1, 2)).min() > 5.0  # in contact all along


@pytest.mark.parametrize("update,completes", [(True, True), (False, False)])
def test_the_updated_jacobian_follows_the_short_demonstration_and_the_fixed_one_fails(
        tmp_path, short_demonstration, update, completes):
    """From 2 mm beside the taught start: with the online update every one of the 300 steps is
    matched (path error well below the 10 mm bead spacing); the conventional fixed Jacobian
    stops on the way (paper 001, Fig. 2), the step named, and the pad halted."""
    _, demo = short_demonstration
    sets = [f"jacobian_servo.demonstration_file={demo}",
            f"jacobian_servo.servo.update_jacobian={str(update).lower()}"]
    if not update:  # where it stops, not the retreats' second tries
        sets.append("jacobian_servo.servo.sequencer.recovery_steps=0")
    m = run("config/experiments/jacobian_object1.yaml", tmp_path, driver="in-process",
            duration_s=8.0, sets=sets)
    assert m["steps_total"] == 300
    assert m["completed"] is completes, (m["steps_matched"], m["failed_step"])
    if completes:
        assert m["steps_matched"] == 300 and m["failed_step"] is None
        assert m["time_to_complete_s"] <= 1.5 * m["teach_duration_s"]
        assert m["path_error_m"]["rms"] < 0.002
        assert (tmp_path / "run.png").is_file() and (tmp_path / "images.png").is_file()
    else:
        assert m["final_status"] == "FAILED" and m["failed_step"] == m["steps_matched"] < 300
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["steps_matched"] == m["steps_matched"]


def test_the_servo_commands_stay_finite_and_within_limits(tmp_path, short_demonstration):
    from tactile_servo.run.in_process import run_pad_loop
    from tactile_servo.run.lifecycle import run_overrides
    from tactile_servo.spec.experiment import load_experiment
    from tactile_servo.spec.pad_nodes import JacobianServoParams

    exp = load_experiment(resolve_config_path("config/experiments/jacobian_object1.yaml"))
    _, demo = short_demonstration
    overrides = run_overrides(exp, seed=3, duration_s=4.0, realtime=False,
                              sets=[f"jacobian_servo.demonstration_file={demo}"], bag=None)
    series, _ = run_pad_loop(exp, overrides, 4.0)
    limits = exp.config("jacobian_servo", JacobianServoParams, sets=overrides).servo.pi
    assert np.all(np.isfinite(series.velocity))
    assert np.all(np.abs(series.velocity) <= np.array(limits.max_velocity) + 1e-12)
    assert len(series.status) == len(series.t_image) == 400


def test_a_missing_demonstration_is_taught_first(tmp_path):
    """As the DDMPC's experiment collects its data: jacobian_object2 with its demonstration
    file missing runs its teach experiment (experiment.collect) into DIR/collect and follows
    the demonstration that made, the one shipped (the same seeded world, bit for bit)."""
    from tactile_servo.core.pad.jacobian_servo import Demonstration

    m = run("config/experiments/jacobian_object2.yaml", tmp_path, driver="in-process",
            duration_s=0.5,
            sets=[f"jacobian_servo.demonstration_file={tmp_path / 'missing.npz'}"])
    made = Demonstration.load(tmp_path / "collect" / "demonstration.npz")
    shipped = Demonstration.load(resolve_config_path("demonstrations/object2.npz"))
    assert m["steps_total"] == made.steps == shipped.steps == 1100
    assert np.array_equal(made.images, shipped.images)
    assert np.array_equal(made.taught_poses, shipped.taught_poses)


def test_the_teach_run_fit_recovers_a_linear_pad_and_averages_a_bead_pattern_away():
    """The conventional fixed Jacobian (least squares over a whole teach run, eq. 20): on images
    linear in y it recovers the slope exactly; on the shipped object-1 demonstration, whose
    image changes along y turn sign every few millimetres, the whole run's fit is a small
    fraction of the start region's slope (paper 001, Fig. 2: one linear map cannot hold along
    the pattern)."""
    from tactile_servo.core.pad.jacobian_servo import Demonstration
    from tactile_servo.tools.fit_jacobian import fit_teach_jacobian

    probes = JacobianFile.load(resolve_config_path("jacobians/start_region_all.npz"))
    rng = np.random.default_rng(5)
    slope = rng.normal(size=(5, 8)) * 1e4  # kPa/m
    ys = np.arange(200) * 1e-4
    linear = Demonstration(np.array([1.0 + slope * y for y in ys]), 100.0, "linear",
                           np.column_stack([ys, np.full(200, -0.008), np.zeros(200)]))
    fit = fit_teach_jacobian(linear, probes, lag=10)
    assert fit.J[:, 0] == pytest.approx(slope.ravel(), rel=1e-4)
    assert np.array_equal(fit.J[:, 1:], probes.J[:, 1:])  # z and roll: the probes'
    shipped = Demonstration.load(resolve_config_path("demonstrations/object1.npz"))
    whole = fit_teach_jacobian(shipped, probes, lag=10)
    assert np.linalg.norm(whole.J[:, 0]) < 0.2 * np.linalg.norm(probes.J[:, 0])
    with pytest.raises(ValueError, match="lag"):
        fit_teach_jacobian(linear, probes, lag=0)


def test_self_similarity_counts_the_next_matching_steps_and_aliases():
    """On a pattern that repeats every 10 mm every step has an alias 10 mm on; on a ramp none."""
    from tactile_servo.analysis.demonstration import self_similarity
    from tactile_servo.core.pad.jacobian_servo import Demonstration

    ys = np.arange(400) * 1e-4  # 40 mm in 0.1 mm steps
    x = (np.arange(8) - 3.5) * 0.003
    periodic = np.array([np.tile(np.cos(2 * np.pi * (x + y) / 0.010), (5, 1)) for y in ys])
    poses = np.column_stack([ys, np.zeros(400), np.zeros(400)])
    stats = self_similarity(Demonstration(periodic, 100.0, "periodic", poses), every=100)
    assert stats["sampled"] == 4 and stats["aliased"] == 4
    assert 5 <= stats["next_matching_median"] <= 20
    ramp = np.array([np.tile(np.exp(-((x - (y - 0.02)) / 0.004) ** 2), (5, 1)) for y in ys])
    assert self_similarity(Demonstration(ramp, 100.0, "one bump", poses), every=100)[
        "aliased"] == 0


def test_regulation_reaches_a_taught_image_from_a_small_offset_and_writes_its_basins(tmp_path):
    """The regulation study on a one-point grid: 1 mm beside the taught start, both Jacobians
    (the probe one is taken there) bring the pad back onto the taught image's pose."""
    from tactile_servo.studies.regulation import RegulationSpec, regulation_study

    spec = RegulationSpec(steps=[0], y_offsets_m=[0.001], z_offsets_m=[0.0],
                          roll_offsets_rad=[0.0], duration_s=2.0)
    result = regulation_study(spec, tmp_path, workers=1)
    assert len(result["rows"]) == 4  # two planes, dynamic and fixed
    assert all(r["converged"] for r in result["rows"]), [r["error"] for r in result["rows"]]
    assert (tmp_path / "basins.png").stat().st_size > 0
    assert json.loads((tmp_path / "regulation.json").read_text())["summary"][
        "step 0, y-z, dynamic"] == "1 of 1"


def pressing_run(tmp_path, sets, seconds=3.0):
    """The servo on the shipped object 1 asked for images three times the taught ones: its law
    drives the pad into the object. The series: the true force and the statuses."""
    from tactile_servo.core.pad.jacobian_servo import Demonstration
    from tactile_servo.run.in_process import run_pad_loop
    from tactile_servo.run.lifecycle import run_overrides
    from tactile_servo.spec.experiment import load_experiment

    taught = Demonstration.load(resolve_config_path("demonstrations/object1.npz"))
    heavy = tmp_path / "heavy.npz"
    Demonstration(taught.images * 3.0, taught.rate_hz, "three times object 1",
                  taught.taught_poses).save(heavy)
    exp = load_experiment(resolve_config_path("config/experiments/jacobian_object1.yaml"))
    overrides = run_overrides(exp, seed=2, duration_s=seconds, realtime=False,
                              sets=[f"jacobian_servo.demonstration_file={heavy}",
                                    "jacobian_servo.servo.search.range_m=0"] + sets, bag=None)
    series, _ = run_pad_loop(exp, overrides, seconds)
    return series, [r["status"] for r in series.status]


def test_pressing_into_the_object_the_servo_backs_off_and_the_watchdog_halts(tmp_path):
    """Without the limit the pad presses past 25 N; with it (the shipped experiment) the z
    backs off before the limit; with the back-off off the watchdog halts and lifts the pad at
    the limit (15 N here, which the law alone reaches in the time). The status reports the
    force every cycle."""
    free, _ = pressing_run(tmp_path, ["jacobian_servo.servo.force.limit_n=10000",
                                      "pad_ik.max_lead=[0,0,0]"])
    assert free.force_n.max() > 25.0
    limited, statuses = pressing_run(tmp_path, [])
    assert limited.force_n.max() <= 20.0
    assert all(np.isfinite(r["contact_force"]) for r in limited.status)
    assert max(r["contact_force"] for r in limited.status) >= 0.6 * 20.0  # it got there
    # the law's back-off off, the limit at 15 N (the image reads about 0.8 of the true force)
    guarded, statuses = pressing_run(tmp_path, ["jacobian_servo.servo.force.back_off_gain_m_s_n=0",
                                                "jacobian_servo.servo.force.limit_n=15",
                                                "pad_ik.max_lead=[0,0,0]"])
    halted = [r for r in guarded.status if r["status"] == "FORCE_LIMIT"]
    assert halted and all(r["contact_force"] >= 15.0 for r in halted)
    assert all(r["velocity_z"] > 0 and r["velocity_y"] == 0 for r in halted)
    assert guarded.force_n.max() < free.force_n.max()


def test_the_commanders_target_never_leads_the_measured_pose_by_more_than_max_lead():
    c = PadCommander(PadCommanderConfig(max_lead=[0.002, 0.001, 0.05]))
    c.start(np.array([0.0, -0.008, 0.0]))
    c.command(np.zeros(3), 0.0)
    for k in range(1, 200):  # the stage blocked where it started, the command pressing down
        c.track(np.array([0.0, -0.008, 0.0]))
        c.command(np.array([0.0, -0.01, 0.0]), 0.01 * k)
    measured = c.ik.pose(np.array([0.0, -0.008, 0.0]))
    assert c.target[1] == pytest.approx(measured[1] - 0.001)
    assert c.lead_clamps > 0
    free = PadCommander(PadCommanderConfig())
    free.start(np.array([0.0, -0.008, 0.0]))
    free.command(np.zeros(3), 0.0)
    for k in range(1, 200):
        free.track(np.array([0.0, -0.008, 0.0]))
        free.command(np.array([0.0, -0.01, 0.0]), 0.01 * k)
    assert free.target[1] < measured[1] - 0.005  # without the bound: down to the z limit


def test_the_tracking_range_study_runs_a_place_fixed_and_dynamic(tmp_path):
    """One place near the end of object 1 (7 mm left): both Jacobians taken there, its rows,
    summary and figure written, the range tracked within what is left of the path."""
    from tactile_servo.studies.tracking_range import TrackingRangeSpec, tracking_range_study

    result = tracking_range_study(TrackingRangeSpec(places_m=[0.150]), tmp_path, workers=1)
    rows = result["rows"]
    assert [r["update"] for r in rows] == [False, True]
    assert all(0.0 <= r["tracked_m"] <= r["rest_m"] + 1e-9 for r in rows)
    assert rows[0]["place_m"] == pytest.approx(0.150, abs=2e-4)
    assert set(result["summary"]) == {"fixed", "dynamic"}
    assert (tmp_path / "tracking_range.png").is_file()
    assert (tmp_path / "tracking_range.json").is_file()
