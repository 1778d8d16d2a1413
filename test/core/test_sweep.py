"""Sweeps on a local Dask cluster (2 workers, 127.0.0.1): the same metrics as the same runs one
by one; failures and time-outs recorded while the sweep goes on; resume skips finished runs."""
import csv
import json

import numpy as np
import pytest

from tactile_servo.paths import resolve_config_path
from tactile_servo.run import run
from tactile_servo.spec.scenarios import load_scenario_set
from tactile_servo.studies.dispatch import RunTask, execute
from tactile_servo.studies.objective import objective
from tactile_servo.studies.spaces import parse_grid
from tactile_servo.studies.sweep import run_sweep

WALL_CLOCK = {"realtime_factor", "layout"}


@pytest.fixture(scope="module")
def short_pid(tmp_path_factory):
    """bottle_pid for 1 s of sim time (a scenario's pushes come later: none acts)."""
    path = tmp_path_factory.mktemp("exp") / "short_pid.yaml"
    path.write_text("experiment:\n  ros__parameters:\n    extends: experiments/bottle_pid.yaml\n"
                    "    name: short_pid\n    duration_s: 1.0\n")
    return str(path)


@pytest.fixture(scope="module")
def swept(short_pid, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    train = load_scenario_set(resolve_config_path("scenarios/bottle_train.yaml"))
    grid = parse_grid(["pid_controller.pid.kp=4.0,-1.0"])  # -1: refused by the PID's checks
    result = run_sweep(short_pid, train, out, count=2, grid=grid, workers=2)
    return result, out, train


def test_a_sweep_gives_the_metrics_of_the_same_runs_done_one_by_one(swept, short_pid):
    result, out, train = swept
    ok = [r for r in result.rows if r["status"] == "ok"]
    assert len(result.rows) == 4 and len(ok) == 2
    for r in ok:
        t = r["task"]
        alone = run(short_pid, None, driver="in-process", seed=t.seed, sets=list(t.sets))
        assert {k: v for k, v in r["metrics"].items() if k not in WALL_CLOCK} == \
            {k: v for k, v in alone.items() if k not in WALL_CLOCK}
        assert t.seed == train.scenario(t.scenario["index"]).sim_seed
    with open(out / "sweep.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 4
    row = next(x for x in table if x["status"] == "ok")
    assert row["param.pid_controller.pid.kp"] == "4.0"
    assert float(row["scenario.bottle_sim.sim.world.bottle.mass_kg"]) > 0
    # the table's RMS error is the run's own: recomputed here from the contact positions the
    # run left in its folder (1 s, no push yet: on the skin throughout, every sample counts)
    from tactile_servo.analysis.bottle import run_series
    from tactile_servo.spec.experiment import load_experiment

    reference = load_experiment(short_pid).param("pid_controller.pid.reference_m")
    assert reference == 0.13
    for row in (x for x in table if x["status"] == "ok"):
        s = run_series(out / "runs" / row["run_id"])
        assert len(s.c_true) > 200 and np.all(np.abs(s.gap) < 0.005)
        rms = np.sqrt(np.mean((s.c_true - reference) ** 2))
        assert float(row["rms_position_error_m"]) == pytest.approx(rms, rel=1e-12)
        assert rms > 1e-4  # a real error (the bottle is put down off the set point), not 0


def test_a_run_that_raises_is_recorded_and_the_sweep_goes_on(swept):
    result, out, _ = swept
    failed = [r for r in result.rows if r["status"] == "error"]
    assert len(failed) == 2 and all(r["task"].point["pid_controller.pid.kp"] == -1.0
                                    for r in failed)
    assert all("kp" in r["error"] for r in failed), failed[0]["error"]
    assert result.scores[1] >= 2 > result.scores[0] == objective(
        [r for r in result.rows if r["task"].point["point"] == 0])


def test_a_run_over_its_time_limit_is_killed_and_recorded(tmp_path, short_pid):
    slow = tmp_path / "slow.yaml"
    slow.write_text("experiment:\n  ros__parameters:\n    extends: experiments/bottle_pid.yaml\n"
                    "    name: slow\n    duration_s: 1000.0\n")
    task = RunTask("slow", str(slow), 1, (), str(tmp_path / "run"), timeout_s=3.0)
    r = execute(task)
    # killed at its limit, not before it (how long after depends on the machine)
    assert r["status"] == "timeout" and "3 s" in r["error"] and r["wall_s"] >= 3.0
    assert json.loads((tmp_path / "run" / "result.json").read_text())["status"] == "timeout"


def test_resume_skips_finished_runs_and_refuses_another_sweep(swept, short_pid):
    result, out, train = swept
    stamps = {r["run_id"]: (out / "runs" / r["run_id"] / "result.json").stat().st_mtime_ns
              for r in result.rows}
    again = run_sweep(short_pid, train, out, count=2, grid=parse_grid(
        ["pid_controller.pid.kp=4.0,-1.0"]), workers=1)
    assert [r["run_id"] for r in again.rows] == [r["run_id"] for r in result.rows]
    assert all((out / "runs" / k / "result.json").stat().st_mtime_ns == v
               for k, v in stamps.items())
    with pytest.raises(ValueError, match="another sweep"):
        run_sweep(short_pid, train, out, count=3, workers=1)


def test_a_bayesian_search_spends_its_budget_and_writes_the_tuned_file(tmp_path, short_pid):
    """Optuna's ask-and-tell on the cluster: budget 4 runs over 2 scenarios = 2 points, each
    scored by the objective; the tuned experiment file extends the experiment with the best."""
    from tactile_servo.spec.experiment import load_experiment
    from tactile_servo.studies.spaces import parse_space
    from tactile_servo.studies.tune import _pareto, point_summary, write_tuned

    train = load_scenario_set(resolve_config_path("scenarios/bottle_train.yaml"))
    result = run_sweep(short_pid, train, tmp_path / "s", count=2, search="bayes", budget=4,
                       space=parse_space(["pid_controller.pid.kp=2.0:6.0",
                                          "pid_controller.pid.ki=0:3:int"]),
                       workers=2)
    assert len(result.points) == 2 and len(result.rows) == 4 and len(result.scores) == 2
    assert all(2.0 <= p["pid_controller.pid.kp"] <= 6.0 and
               isinstance(p["pid_controller.pid.ki"], int) for p in result.points)
    summary = point_summary(result.rows, 0)
    assert summary["runs"] == 2 and summary["objective"] == result.scores[0]
    record = {"controller": "pid", "count": 2, "scenarios": "scenarios/bottle_train.yaml",
              "budget_runs": 4, "search": "test", "objective": "test",
              "best": {**summary, "values": result.points[0]}}
    path = tmp_path / "short_pid_tuned.yaml"
    write_tuned(path, short_pid, result.points[0], record)
    exp = load_experiment(path)
    assert exp.param("pid_controller.pid.kp") == pytest.approx(result.points[0][
        "pid_controller.pid.kp"], abs=1e-6)
    assert exp.run.duration_s == 1.0  # the rest from the extended file
    import numpy as np

    assert _pareto(np.array([[1, 3], [2, 2], [3, 3], [2, 4]])).tolist() == \
        [True, True, False, False]


def test_a_sweeps_fixed_sets_override_the_scenario_and_the_point_overrides_them(tmp_path):
    from tactile_servo.studies.dispatch import make_tasks

    train = load_scenario_set(resolve_config_path("scenarios/bottle_train.yaml"))
    fixed = ("bottle_sim.sim.world.bottle.mass_kg=0.7", "pid_controller.pid.kp=1.0")
    task, = make_tasks("x.yaml", train.scenarios(1), [{"pid_controller.pid.kp": 5.0}], tmp_path,
                       "in-process", 10.0, sets=fixed)
    last = {}
    for s in task.sets:  # the run applies them in order: the last one of a key wins
        key, _, value = s.partition("=")
        last[key] = value
    assert last["bottle_sim.sim.world.bottle.mass_kg"] == "0.7"
    assert last["pid_controller.pid.kp"] == "5.0"
    assert any(s.startswith("bottle_sim.sim.world.bottle.mass_kg=") and s != fixed[0]
               for s in task.sets)  # the scenario's own draw came first


def test_a_bad_fixed_set_is_refused_before_any_run(tmp_path, short_pid):
    from tactile_servo.core.config import ConfigError

    train = load_scenario_set(resolve_config_path("scenarios/bottle_train.yaml"))
    with pytest.raises(ConfigError, match="node one of"):
        run_sweep(short_pid, train, tmp_path, count=1, sets=["no_such_node.x=1"], workers=1)
    assert not (tmp_path / "runs").exists()


def test_the_local_cluster_listens_on_loopback_only():
    """Scheduler, workers and their nannies on 127.0.0.1: nothing uses an external address."""
    from tactile_servo.studies.dispatch import cluster_client

    client, cluster = cluster_client(None, 2)
    try:
        info = client.scheduler_info()
        addresses = [info["address"], *info["workers"]]
        addresses += [n for n in client.run(lambda dask_worker: dask_worker.nanny).values() if n]
        assert len(addresses) >= 3
        assert all(a.startswith("tcp://127.0.0.1:") for a in addresses), addresses
        assert not cluster.dashboard_link or "127.0.0.1" in cluster.dashboard_link
    finally:
        client.close()
        cluster.close()


def test_a_choice_dimension_sets_its_linked_parameters_with_it():
    from tactile_servo.studies.spaces import Space, parse_space, random_points

    (rate,) = parse_space(["a.rate=choice:1,2,3"])
    assert rate.choices == (1, 2, 3)
    linked = Space("a.rate", choices=(1, 2), linked=(("a.data", ("x.npz", "y.npz")),))
    points = random_points([linked, *parse_space(["a.k=0:1"])], 40, seed=3)
    assert {(p["a.rate"], p["a.data"]) for p in points} == {(1, "x.npz"), (2, "y.npz")}
    with pytest.raises(ValueError, match="one value per choice"):
        Space("a.rate", choices=(1, 2), linked=(("a.data", ("x.npz",)),))
    with pytest.raises(ValueError, match="choice"):
        parse_space(["a.rate=choice:1"])


def test_the_ddmpc_tuner_keeps_the_papers_structure_and_searches_only_its_weights_and_limits():
    from tactile_servo.spec.experiment import load_experiment
    from tactile_servo.studies.tune import EXPERIMENTS, SPACES

    exp = load_experiment(resolve_config_path(EXPERIMENTS["ddmpc"]))
    ddmpc = "ddmpc_controller.controller."
    assert (exp.param(ddmpc + "ddmpc.horizon"), exp.param(ddmpc + "ddmpc.data_length"),
            exp.param(ddmpc + "sample_every")) == (50, 200, 1)  # L, N, every 250 Hz frame
    assert exp.param("bottle_sim.sim.skin.scan.frame_rate_hz") == 250.0
    searched = {s.param for s in SPACES["ddmpc"]}
    assert searched and all(p.startswith(ddmpc + "ddmpc.") for p in searched)
    assert not searched & {ddmpc + "ddmpc.horizon", ddmpc + "ddmpc.data_length",
                           ddmpc + "sample_every", "ddmpc_controller.dataset_file"}


def test_the_objective_ranks_falls_first_then_how_long_the_bottle_stayed_then_the_error():
    from tactile_servo.studies.objective import objective

    def row(fell, on_s=20.0, rms=0.002, status="ok"):
        return {"status": status, "metrics": {"bottle_fell": fell, "time_on_skin_s": on_s,
                                              "duration_s": 20.0, "rms_position_error_m": rms}}

    kept_small, kept_large = [row(False, rms=0.001)] * 2, [row(False, rms=0.004)] * 2
    assert objective(kept_small) < objective(kept_large) < 1.0
    one_fall = [row(False), row(True, on_s=19.0)]
    assert 1.0 < objective(one_fall) < 2.0 and objective(kept_large) < objective(one_fall)
    # every run falls: the later the falls, the better; a failed run counts as at once
    early, late = [row(True, on_s=2.0)] * 2, [row(True, on_s=15.0)] * 2
    assert 2.0 < objective(late) < objective(early) < 3.0
    assert objective([row(True, on_s=2.0), row(False, status="error")]) > objective(early)


def test_both_tuners_search_the_same_input_limits():
    """Saturation and rate limit over the same ranges for both (the DDMPC's rate limit is per
    control step, at 250 Hz)."""
    from tactile_servo.studies.tune import SPACES

    pid = {s.param.rsplit(".", 1)[1]: s for s in SPACES["pid"]}
    ddmpc = {s.param.rsplit(".", 1)[1]: s for s in SPACES["ddmpc"]}
    assert (pid["alpha_limit_rad"].low, pid["alpha_limit_rad"].high) == \
        (ddmpc["u_max_rad"].low, ddmpc["u_max_rad"].high)
    rate, step = pid["alpha_rate_limit_rad_s"], ddmpc["du_max_rad"]
    assert (rate.low, rate.high, rate.log) == pytest.approx((250.0 * step.low, 250.0 * step.high,
                                                              step.log))


def test_with_an_effort_weight_the_objective_prefers_the_gentler_of_two_equal_errors():
    from tactile_servo.studies.objective import objective

    def row(rms, tv):
        return {"status": "ok", "metrics": {"bottle_fell": False, "time_on_skin_s": 20.0,
                                            "duration_s": 20.0, "rms_position_error_m": rms,
                                            "command_total_variation_common_rate_rad": tv}}

    calm, busy = [row(0.005, 2.0)] * 2, [row(0.005, 8.0)] * 2
    assert objective(calm) == objective(busy)  # the error alone: the effort is not seen
    assert objective(calm, effort_weight=1.0) < objective(busy, effort_weight=1.0) < 1.0
    # 10 mm of error weighs as 0.1 rad/s of total variation (2 rad in 20 s) at weight 1
    assert objective([row(0.015, 2.0)], 1.0) == pytest.approx(objective([row(0.005, 4.0)], 1.0))
    fallen = [row(0.005, 2.0), {"status": "ok", "metrics": {
        "bottle_fell": True, "time_on_skin_s": 10.0, "duration_s": 20.0,
        "rms_position_error_m": 0.01, "command_total_variation_common_rate_rad": 1.0}}]
    assert objective(fallen, 1.0) > 1.0 > objective(busy, 1.0)  # falls still come first


def test_each_ddmpc_weights_range_reaches_from_negligible_to_dominant():
    """The tuner's ranges of the input's weights span the region where they act: at the low
    end multiplying one by ten moves the shipped DDMPC's law by under 2 %, at the high end by
    over 5 % (measured on the shipped data, the other weights as shipped)."""
    from tactile_servo.core.bottle.ddmpc_law import law_change
    from tactile_servo.spec.experiment import load_experiment
    from tactile_servo.studies.tune import EXPERIMENTS, SPACES
    from tactile_servo.tools.ddmpc_law import controller_of

    _, servo = controller_of(load_experiment(resolve_config_path(EXPERIMENTS["ddmpc"])), [])
    mpc = servo.mpc
    space = {s.param.rsplit(".", 1)[1]: s for s in SPACES["ddmpc"]}
    for name in ("r_input", "r_input_change"):  # the input's weights, normalised
        s = space[name]
        assert s.log and law_change(mpc, name, s.low) < 0.02, name
        assert law_change(mpc, name, s.high / 10) > 0.05, name
    # the regularisation acts wherever it is in its range (it is what keeps h off the noise)
    assert law_change(mpc, "lambda_h", space["lambda_h"].high / 10) > 0.05
