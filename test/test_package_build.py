"""The package builds with colcon like any ament_python package and installs where ros2 run looks."""
import os
import shutil
import subprocess
import sys
from importlib.metadata import distribution
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[1]


def console_scripts():
    eps = distribution("tactile_servo").entry_points
    return sorted(ep.name for ep in eps if ep.group == "console_scripts")


def test_every_node_is_a_console_script():
    from tactile_servo.node_registry import NODES, node_class, params_class

    assert set(NODES) | {"tactile-servo", "graph_container"} <= set(console_scripts())
    for name in NODES:  # the registry points at real classes
        assert node_class(name).__name__ and params_class(name).__name__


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
    for name in console_scripts():
        exe = install / "lib/tactile_servo" / name
        assert exe.is_file() and os.access(exe, os.X_OK), name
