"""Scenario sets: reproducible draws, disjoint training and evaluation sets, checked files."""
import numpy as np
import pytest

from tactile_servo.core.config import ConfigError
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.scenarios import load_scenario_set


@pytest.fixture(scope="module")
def train():
    return load_scenario_set(resolve_config_path("scenarios/bottle_train.yaml"))


@pytest.fixture(scope="module")
def evaluation():
    return load_scenario_set(resolve_config_path("scenarios/bottle_eval.yaml"))


def test_draws_are_reproducible_from_the_seed_and_each_scenario_alone(train):
    a = train.scenarios(20)
    b = load_scenario_set(train.path).scenarios(20)
    assert a == b
    assert train.scenario(13) == a[13]  # drawn alone, the same
    assert len({s.sim_seed for s in a}) == 20 and len({s.values["bottle_sim.sim.world.bottle.mass_kg"]
                                                      for s in a}) == 20


def test_draws_stay_in_their_ranges_and_pushes_come_apart_in_the_window(train):
    for s in train.scenarios(200):
        v = s.values
        assert 0.35 <= v["bottle_sim.sim.world.bottle.mass_kg"] <= 0.65
        assert 0.0245 <= v["bottle_sim.sim.world.bottle.radius_m"] <= 0.0455
        assert 100000 <= s.sim_seed <= 199999
        times = v["bottle_sim.sim.world.disturbance.times_s"]
        impulses = v["bottle_sim.sim.world.disturbance.impulses_n_s"]
        assert 1 <= len(times) == len(impulses) <= 3
        assert all(3.0 - 1e-9 <= t <= 17.0 + 1e-9 for t in times)
        assert np.all(np.diff(times) >= 4.0 - 1e-6)
        assert all(0.01 <= abs(i) <= 0.045 for i in impulses)
    signs = [np.sign(i) for s in train.scenarios(200)
             for i in s.values["bottle_sim.sim.world.disturbance.impulses_n_s"]]
    assert 0.3 < np.mean(np.array(signs) > 0) < 0.7  # both signs


def test_training_and_evaluation_sets_share_no_scenario(train, evaluation):
    """By construction: their simulation seeds come from disjoint ranges."""
    assert train.sim_seeds[1] < evaluation.sim_seeds[0] or \
        evaluation.sim_seeds[1] < train.sim_seeds[0]
    a, b = train.scenarios(), evaluation.scenarios()
    assert not {s.sim_seed for s in a} & {s.sim_seed for s in b}
    assert not {tuple(s.sets()) for s in a} & {tuple(s.sets()) for s in b}


def test_a_scenario_is_a_list_of_overrides_the_runner_takes(train):
    from tactile_servo.spec.experiment import load_experiment, parse_sets

    exp = load_experiment(resolve_config_path("experiments/bottle_pid.yaml"))
    sets = parse_sets(train.scenario(0).sets(), exp)
    assert set(sets) == {"bottle_sim", "forearm_ik"}
    assert isinstance(sets["bottle_sim"]["sim.world.disturbance.times_s"], list)
    amplitude = sets["forearm_ik"]["trajectory.amplitude_m"]  # a list value survives the text
    assert isinstance(amplitude, list) and len(amplitude) == 3


@pytest.mark.parametrize("change,field", [
    ({"sim_seeds": [5, 1]}, "sim_seeds"),
    ({"draws": {"mass": {"uniform": [0, 1]}}}, "draws.mass"),
    ({"draws": {"a.b": {"normal": [0, 1]}}}, "draws.a.b"),
    ({"colour": "red"}, "colour"),
    ({"pushes": {"param": "a.b", "count": [1, 9], "window_s": [0, 10], "min_gap_s": 4,
                 "impulse_n_s": [0, 1]}}, "pushes.count"),
])
def test_a_bad_set_is_refused_naming_the_field(tmp_path, change, field):
    import yaml

    doc = {"name": "x", "seed": 1, "sim_seeds": [1, 10], "count": 3, **change}
    path = tmp_path / "set.yaml"
    path.write_text(yaml.safe_dump({"scenarios": doc}))
    with pytest.raises(ConfigError) as err:
        load_scenario_set(path)
    assert err.value.name.endswith(f"scenarios.{field}"), err.value.name


def test_the_pad_sets_are_disjoint_and_draw_the_start_pose_per_element():
    train = load_scenario_set(resolve_config_path("scenarios/pad_train.yaml"))
    evaluation = load_scenario_set(resolve_config_path("scenarios/pad_eval.yaml"))
    assert train.sim_seeds[1] < evaluation.sim_seeds[0]
    key = "pad_sim.sim.world.initial_pose"
    poses = np.array([s.values[key] for s in evaluation.scenarios(50)])
    assert poses.shape == (50, 3)
    assert np.all(np.abs(poses[:, 0]) <= 0.005) and np.all(np.abs(poses[:, 2]) <= 0.02)
    assert np.all((poses[:, 1] >= -0.0085) & (poses[:, 1] <= -0.0075))
    assert np.ptp(poses[:, 0]) > 0.008  # the elements are drawn apart, each over its range
    assert f"{key}=[" in evaluation.scenario(0).sets()[0]
