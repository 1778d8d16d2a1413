"""Typed config dataclasses: ranges, cross-field checks, dotted names in errors."""
from pathlib import Path

import pytest

from sim_bridge.bottle.arm_world import WorldConfig
from sim_bridge.bottle.simulation import BottleSimulationConfig
from sim_bridge.bottle.skin import SkinConfig
from tactile_servo.core.config import ConfigError, flatten, from_flat, to_ros_yaml, validate
from tactile_servo.nodes.registry import NODES


def test_defaults_are_valid_and_every_leaf_is_documented():
    cfg = validate(BottleSimulationConfig())
    infos = list(flatten(cfg))
    assert len(infos) > 30
    assert all(i.doc for i in infos)
    assert "world.physics.rate_hz" in {i.name for i in infos}


@pytest.mark.parametrize("name, value, fragment", [
    ("skin.readout.noise_counts", -1.0, "[0, 100000] counts"),
    ("world.physics.rate_hz", 50.0, "[1000, 20000] Hz"),
    ("skin.scan.frame_rate_hz", float("nan"), "finite"),
    ("world.physics.solver_iterations", 2.5, "integer"),
    ("skin.readout.stuck_tactels", [3, -2], "[0, inf]"),
])
def test_out_of_range_values_are_rejected_with_their_name(name, value, fragment):
    with pytest.raises(ConfigError) as err:
        from_flat(BottleSimulationConfig, {name: value})
    expected = name + ("[1]" if isinstance(value, list) else "")
    assert err.value.name == expected
    assert fragment in str(err.value)


def test_cross_field_checks_name_the_full_path():
    with pytest.raises(ConfigError) as err:
        from_flat(BottleSimulationConfig, {"world.disturbance.times_s": [1.0, 2.0],
                                     "world.disturbance.impulses_n_s": [0.1]})
    assert err.value.name == "world.disturbance.impulses_n_s"
    with pytest.raises(ConfigError) as err:
        from_flat(WorldConfig, {"arm.initial_positions_rad": [0.0] * 6})
    assert err.value.name == "arm.initial_positions_rad"


def test_integers_are_accepted_for_floats():
    cfg = from_flat(BottleSimulationConfig, {"world.physics.rate_hz": 2400})
    assert isinstance(cfg.world.physics.rate_hz, float) and cfg.world.physics.rate_hz == 2400.0


def test_noise_free_switches_every_readout_effect_off():
    r = SkinConfig().noise_free().readout
    assert (r.noise_counts, r.drift_counts, r.gain_mismatch_std, r.quantize,
            r.dead_from_calibration) == (0.0, 0.0, 0.0, False, False)


def test_ros_yaml_lists_every_parameter():
    import yaml

    doc = yaml.safe_load(to_ros_yaml(BottleSimulationConfig, "n"))["n"]["ros__parameters"]

    def leaves(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from leaves(v, f"{prefix}{k}.")
            else:
                yield prefix + k
    assert set(leaves(doc)) == {i.name for i in flatten(BottleSimulationConfig)}


def test_an_experiment_that_extends_another_gets_its_sections_under_its_own(tmp_path):
    from tactile_servo.paths import resolve_config_path
    from tactile_servo.spec.experiment import load_experiment

    base = load_experiment(resolve_config_path("experiments/bottle_ddmpc.yaml"))
    variant = load_experiment(resolve_config_path(
        "experiments/faults/bottle_ddmpc_sensor_faults.yaml"))
    assert variant.files == [*base.files, variant.path]  # the nodes' --params-file order
    assert base.files[0].name == "bottle_250hz.yaml"  # the base of the bottle experiments
    assert variant.name == "bottle_ddmpc_sensor_faults" and variant.nodes == base.nodes
    assert variant.run.lockstep_sets == base.run.lockstep_sets
    assert variant.param("bottle_sim.sim.world.disturbance.times_s") == [5.0, 10.0, 15.0]
    assert variant.param("bottle_sim.sim.faults.skin_pause_at_s") == [6.0]
    own = {k: v for k, v in variant.params["ddmpc_controller"].items()
           if not k.startswith("controller.solver_faults.")}
    assert own == base.params["ddmpc_controller"]  # the rest comes from the base file
    assert variant.param("ddmpc_controller.controller.solver_faults.at_s") == [13.0]


def test_an_experiment_extending_a_missing_file_or_itself_is_refused(tmp_path):
    from tactile_servo.spec.experiment import load_experiment

    missing = tmp_path / "a.yaml"
    missing.write_text("experiment:\n  ros__parameters:\n    extends: nowhere.yaml\n")
    with pytest.raises(ConfigError, match="extends"):
        load_experiment(missing)
    loop = tmp_path / "b.yaml"
    loop.write_text(f"experiment:\n  ros__parameters:\n    extends: {loop}\n")
    with pytest.raises(ConfigError, match="extends"):
        load_experiment(loop)


@pytest.mark.parametrize("node", sorted(NODES))
def test_the_shipped_parameter_files_are_what_the_dataclasses_generate(node):
    """config/<node>.yaml is `tactile-servo params <node>`: a new or changed parameter shows up
    in the file users start from (one source of truth: the dataclasses)."""
    from tactile_servo.paths import resolve_config_path
    from tactile_servo.tools.params import parameter_file

    expected = parameter_file(node)
    assert resolve_config_path(f"{node}.yaml").read_text() == expected


def test_an_experiments_shared_section_reaches_the_nodes_that_declare_its_keys(tmp_path):
    """``/**`` in an experiment file: as ROS applies it, each key goes to the nodes that declare
    it (their own section wins); a key no node declares is listed as ignored, not refused; an
    unknown key in a node's own section is refused."""
    import yaml

    from tactile_servo.spec.experiment import load_experiment

    base = Path(__file__).resolve().parents[2] / "config" / "experiments"
    doc = yaml.safe_load((base / "bottle_pid.yaml").read_text())
    doc["experiment"]["ros__parameters"]["extends"] = str(base / "base" / "bottle_250hz.yaml")
    doc["/**"] = {"ros__parameters": {"use_sim_time": False, "robot_name": "trx",
                                      "pid": {"kp": 9.0}, "input": {"max_gap_s": 0.25}}}
    path = tmp_path / "shared.yaml"
    path.write_text(yaml.safe_dump(doc))
    exp = load_experiment(path)
    pid = exp.node_params("pid_controller")
    assert pid["input.max_gap_s"] == 0.25  # from /**
    assert pid["pid.kp"] == doc["pid_controller"]["ros__parameters"]["pid"]["kp"]  # its own
    assert all(exp.node_params(n)["use_sim_time"] is False for n in exp.nodes)
    assert "pid.kp" not in exp.node_params("forearm_ik")
    assert sorted(exp.ignored_shared) == sorted(
        [f"{n}.robot_name" for n in exp.nodes] + [f"{n}.{k}" for n in exp.nodes
                                                  if n != "pid_controller"
                                                  for k in ("pid.kp", "input.max_gap_s")])
    doc["forearm_ik"] = {"ros__parameters": {"robot_name": "trx"}}
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=r"forearm_ik\.robot_name.*unknown"):
        load_experiment(path)


def test_a_config_error_survives_pickling_as_a_worker_process_sends_it():
    import pickle

    from tactile_servo.core.config import ConfigError
    error = pickle.loads(pickle.dumps(ConfigError("servo.gain", [1, 2], "3 values")))
    assert (error.name, error.value, error.allowed) == ("servo.gain", [1, 2], "3 values")
    assert str(error) == "parameter 'servo.gain' = [1, 2] is invalid: allowed 3 values"


def test_params_with_an_experiment_shows_the_values_it_runs_and_which_differ():
    """``tactile-servo params NODE --experiment FILE``: the node's values as that experiment
    runs it (its section over the defaults), the differing ones listed with their defaults;
    the file read back is that configuration."""
    import yaml

    from tactile_servo.core.config import flatten_params, from_flat
    from tactile_servo.nodes.registry import params_class
    from tactile_servo.paths import resolve_config_path
    from tactile_servo.spec.experiment import load_experiment
    from tactile_servo.tools.params import experiment_parameter_file

    text = experiment_parameter_file("pid_controller", "experiments/bottle_pid.yaml")
    exp = load_experiment(resolve_config_path("experiments/bottle_pid.yaml"))
    runs = exp.config("pid_controller", params_class("pid_controller"))
    values = flatten_params(yaml.safe_load(text)["pid_controller"]["ros__parameters"])
    assert from_flat(params_class("pid_controller"), values) == runs
    assert runs.pid.kp != params_class("pid_controller")().pid.kp  # the tuned gains
    assert f"#   pid.kp: {runs.pid.kp!r} (default 3.0)" in text.splitlines()


def test_no_shipped_file_names_a_machine_path():
    """The data products under config/ say where they came from by experiment, seed and
    commit, never by a folder of the machine that made them."""
    import re

    import numpy as np

    from tactile_servo.analysis.provenance import run_source
    from tactile_servo.paths import config_dir

    machine = re.compile(r"(^|[\s'\"(=])/(work|tmp|home|root|Users|var)/")
    for path in sorted(config_dir().rglob("*")):
        if path.suffix == ".npz":
            data = np.load(path, allow_pickle=False)
            texts = [str(data[k]) for k in data.files if data[k].dtype.kind == "U"]
        elif path.suffix in (".yaml", ".json", ".csv"):
            texts = [path.read_text()]
        else:
            continue
        for text in texts:
            assert not machine.search(text), (path, machine.search(text).group(0))
    source = run_source("in-process", "bottle_ddmpc_collect", 7)
    assert re.fullmatch(r"in-process run of bottle_ddmpc_collect seed 7, "
                        r"(commit [0-9a-f]{7,}(-dirty)?|version \S+)", source), source


def test_the_shipped_dataset_holds_what_the_docs_say():
    """docs/measurements.md gives the shipped DDMPC dataset's size; this keeps it true."""
    import numpy as np

    from tactile_servo.paths import config_dir

    u = np.load(config_dir() / "datasets" / "bottle_ddmpc.npz", allow_pickle=False)["u"]
    assert len(u) == 1000
