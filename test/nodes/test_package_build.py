"""The package builds with colcon like any ament_python package and installs where ros2 run looks."""
import os
import shutil
import subprocess
import sys
from importlib.metadata import distribution
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[2]


def console_scripts() -> dict[str, str]:
    eps = distribution("tactile_servo").entry_points
    return {ep.name: ep.value for ep in eps if ep.group == "console_scripts"}


def test_every_node_is_a_console_script_running_its_registered_node():
    """The installed executables are the registry's (one list for setup.py, the container and
    the params command): each runs its module's main(), whose module holds a ROS node class
    and a parameters dataclass the node declares."""
    import dataclasses

    from rclpy.node import Node

    from tactile_servo.core.config import flatten
    from tactile_servo.nodes.registry import NODES, node_class, node_module, params_class

    scripts = console_scripts()
    for name, entry in NODES.items():
        assert scripts.get(name) == f"{entry.module}:main", name
        assert callable(node_module(name).main), name
        assert issubclass(node_class(name), Node), name
        assert dataclasses.is_dataclass(params_class(name)) and list(flatten(params_class(name)))
    assert scripts["tactile-servo"] == "tactile_servo.cli:main"
    assert scripts["graph_container"] == "tactile_servo.nodes.graph_container:main"
    assert scripts["world_pictures"] == "sim_bridge.pictures:main"
    assert set(scripts) == {*NODES, "tactile-servo", "graph_container", "world_pictures"}


def test_colcon_build_installs_marker_config_and_executables(tmp_path):
    colcon = shutil.which("colcon", path=str(Path(sys.executable).parent)) or shutil.which("colcon")
    if colcon is None:
        pytest.fail("colcon is not installed: pip install '.[test]'")
    src = tmp_path / "src" / "tactile_servo"
    # A copy, so the build leaves no egg-info or build folders in the checkout.
    shutil.copytree(SOURCE, src, ignore=shutil.ignore_patterns(
        ".git", ".venv", "build", "install", "log", "*.egg-info", "__pycache__", "demo_out"))
    result = subprocess.run(
        [colcon, "--log-base", str(tmp_path / "log"), "build", "--merge-install",
         "--base-paths", str(tmp_path / "src"), "--build-base", str(tmp_path / "build"),
         "--install-base", str(tmp_path / "install")],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
        env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert result.returncode == 0, result.stdout + result.stderr
    install = tmp_path / "install"
    assert (install / "share/ament_index/resource_index/packages/tactile_servo").is_file()
    assert (install / "share/tactile_servo/package.xml").is_file()
    assert (install / "share/tactile_servo/config/bottle_sim.yaml").is_file()
    assert (install / "share/tactile_servo/config/skin/forearm_calibration.csv").is_file()
    # the robot descriptions, where paths.share_dir("urdf") finds them through the ament index
    assert (install / "share/tactile_servo/urdf/trx_arm.urdf").is_file()
    # ros2 launch tactile_servo <name>.launch.xml finds them here
    launched = sorted(p.name for p in (install / "share/tactile_servo/launch").iterdir())
    assert launched == sorted(p.name for p in (SOURCE / "launch").glob("*.launch.xml"))
    for name in console_scripts():
        exe = install / "lib/tactile_servo" / name
        assert exe.is_file() and os.access(exe, os.X_OK), name
