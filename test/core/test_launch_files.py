"""The package's launch files: generated from the experiments, parseable, naming installed
executables and existing params files (``ros2 launch`` itself is not installable here; the graph
test starts one file's nodes as listed)."""
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tactile_servo.core.config import ConfigError
from tactile_servo.nodes.registry import NODES
from tactile_servo.spec.experiment import load_experiment
from tactile_servo.tools.launch_files import (LAUNCHED, file_parameters, launch_file_name,
                                             launch_xml, read_launch)
from tactile_servo.paths import resolve_config_path

pytestmark = pytest.mark.core
LAUNCH_DIR = Path(__file__).resolve().parents[2] / "launch"


def test_the_launch_folder_holds_exactly_the_generated_files():
    assert sorted(p.name for p in LAUNCH_DIR.glob("*.launch.xml")) == sorted(
        launch_file_name(e) for e in LAUNCHED)
    for experiment, clock in LAUNCHED.items():
        path = LAUNCH_DIR / launch_file_name(experiment)
        assert path.read_text() == launch_xml(experiment, realtime=clock == "realtime"), (
            f"{path} is stale: tactile-servo launch-file --all launch")


@pytest.mark.parametrize("experiment", sorted(LAUNCHED))
def test_a_launch_file_names_installed_executables_existing_files_and_the_runners_overrides(
        experiment):
    path = LAUNCH_DIR / launch_file_name(experiment)
    root = ET.parse(path).getroot()  # well-formed XML
    assert root.tag == "launch"
    exp = load_experiment(resolve_config_path(experiment))
    nodes = read_launch(path, {"seed": "7", "duration": "2.5"})
    assert [n.name for n in nodes] == exp.nodes  # every node of the experiment, once
    for node in nodes:
        assert node.executable in NODES  # a console script of setup.py (ros2 run names)
        assert node.params_files == exp.files and all(f.is_file() for f in node.params_files)
        assert set(file_parameters(node)) >= set(exp.node_params(node.name))
    sim = next(n for n in nodes if n.name == exp.run.simulator)
    assert sim.params[exp.run.seed_param] == 7 and sim.params["clock.duration_s"] == 2.5
    realtime = LAUNCHED[experiment] == "realtime"
    assert sim.params["clock.mode"] == ("realtime" if realtime else "lockstep")
    assert sim.params["clock.start_when_subscribed"] == list(exp.run.start_when_subscribed)
    if exp.run.recorder:
        recorder = next(n for n in nodes if n.name == exp.run.recorder)
        assert recorder.params["output_dir"] == f"bags/{exp.name}"
        assert recorder.params["use_sim_time"] is True


def test_reading_a_launch_file_refuses_what_it_cannot_substitute(tmp_path):
    path = LAUNCH_DIR / "bottle_pid.launch.xml"
    with pytest.raises(ConfigError, match="argument sede"):
        read_launch(path, {"sede": "3"})
    bad = tmp_path / "bad.launch.xml"
    bad.write_text(path.read_text().replace("$(var seed)", "$(env SEED)"))
    with pytest.raises(ConfigError, match="env SEED"):
        read_launch(bad)
