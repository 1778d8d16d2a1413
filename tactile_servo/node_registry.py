"""The package's nodes, by executable name: where each node's class and parameters live.

One source of truth for the ``tactile-servo params`` command, the single-process graph container
(:mod:`tactile_servo.ros.container`) and the test that ``setup.py`` installs an executable for
each. No ROS import (entries are import paths).
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["NodeEntry", "NODES", "node_class", "params_class"]


@dataclass(frozen=True)
class NodeEntry:
    module: str  # has main() (the console script) and the classes below
    node_class: str
    params_class: str


NODES: dict[str, NodeEntry] = {
    "bottle_sim": NodeEntry("sim_bridge.bottle_sim_node", "BottleSimNode", "BottleSimParams"),
    "tactile_features": NodeEntry("tactile_servo.nodes.tactile_features", "TactileFeaturesNode",
                                  "TactileFeaturesParams"),
    "pid_controller": NodeEntry("tactile_servo.nodes.pid_controller", "PidControllerNode",
                                "PidControllerParams"),
    "ddmpc_controller": NodeEntry("tactile_servo.nodes.ddmpc_controller", "DdmpcControllerNode",
                                  "DdmpcControllerParams"),
    "forearm_ik": NodeEntry("tactile_servo.nodes.forearm_ik", "ForearmIkNode", "ForearmIkParams"),
    "bag_recorder": NodeEntry("tactile_servo.nodes.bag_recorder", "BagRecorderNode",
                              "BagRecorderParams"),
}


def node_class(name: str) -> type:
    e = NODES[name]
    return getattr(importlib.import_module(e.module), e.node_class)


def params_class(name: str) -> type:
    e = NODES[name]
    return getattr(importlib.import_module(e.module), e.params_class)
