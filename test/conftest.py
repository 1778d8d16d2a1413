"""Test session set-up: every ROS process of this run is isolated on this machine.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` reserved for this run (lock
file per id) are set here, before any test imports rclpy; child processes inherit them.
"""
import os

from tactile_servo.graph import isolate_ros_environment

isolate_ros_environment()
assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"

# Test tiers (README "Tests"): select with -m core / -m nodes / -m graph; CI runs all of them.
TIERS = {
    "graph": {"test_closed_loop"},  # full node graphs, lockstep, seconds to minutes each
    "nodes": {"test_nodes", "test_pad_nodes", "test_sim_node", "test_recorder",
              "test_package_build", "test_fuzz",
              "test_node_main", "test_replay", "test_live_params",
              "test_live_view"},  # single nodes as processes (or rclpy in process)
}


def pytest_collection_modifyitems(config, items):
    import pytest

    for item in items:
        module = item.module.__name__.rpartition(".")[2]
        tier = next((t for t, mods in TIERS.items() if module in mods), "core")
        item.add_marker(getattr(pytest.mark, tier))
