"""Test session set-up: every ROS process of this run is isolated on this machine.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` reserved for this run (lock
file per id) are set here, before any test imports rclpy; child processes inherit them.

Test tiers (README "Tests"), by folder: ``core/`` (no ROS process), ``nodes/`` (one node as a
process, or rclpy in this one), ``graph/`` (whole experiments through the node graph). Select one
with ``-m core``, ``-m nodes`` or ``-m graph``; CI runs all of them.
"""
import os
from pathlib import Path

import pytest

from tactile_servo.run.processes import isolate_ros_environment

isolate_ros_environment()
assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"

HERE = Path(__file__).resolve().parent
TIERS = ("core", "nodes", "graph")


@pytest.fixture
def saved_figures(monkeypatch):
    """Every matplotlib figure a test's code saves, by file name, to look into what it drew
    (the files are written as before)."""
    import matplotlib.figure

    saved = {}
    real_savefig = matplotlib.figure.Figure.savefig

    def keep(fig, fname, *args, **kwargs):
        saved[Path(fname).name] = fig
        return real_savefig(fig, fname, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    return saved


def pytest_collection_modifyitems(config, items):
    for item in items:
        tier = Path(item.fspath).resolve().relative_to(HERE).parts[0]
        if tier not in TIERS:
            raise pytest.UsageError(f"{item.nodeid}: a test lives in a tier folder, one of "
                                    f"{TIERS}")
        item.add_marker(getattr(pytest.mark, tier))
