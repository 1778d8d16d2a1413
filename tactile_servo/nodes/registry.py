"""The package's nodes, by executable name: where each node's class and parameters live.

One source of truth for ``setup.py`` (a console script per node, ``<module>:main``), the
``tactile-servo params`` command, the graph container (:mod:`tactile_servo.nodes.graph_container`)
and the replay. Standard library only (entries are import paths): ``setup.py`` runs this file on
its own, before the package is installed.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["NodeEntry", "NODES", "node_class", "params_class", "node_module"]


@dataclass(frozen=True)
class NodeEntry:
    module: str  # has main() (the console script) and the classes below
    node_class: str
    params_class: str


NODES: dict[str, NodeEntry] = {
    "bottle_sim": NodeEntry("sim_bridge.bottle.node", "BottleSimNode", "BottleSimParams"),
    "tactile_features": NodeEntry("tactile_servo.nodes.tactile_features", "TactileFeaturesNode",
                                  "TactileFeaturesParams"),
    "pid_controller": NodeEntry("tactile_servo.nodes.pid_controller", "PidControllerNode",
                                "PidControllerParams"),
    "ddmpc_controller": NodeEntry("tactile_servo.nodes.ddmpc_controller", "DdmpcControllerNode",
                                  "DdmpcControllerParams"),
    "forearm_ik": NodeEntry("tactile_servo.nodes.forearm_ik", "ForearmIkNode", "ForearmIkParams"),
    "ball_sim": NodeEntry("sim_bridge.ball.node", "BallSimNode", "BallSimParams"),
    "ball_pid_controller": NodeEntry("tactile_servo.nodes.ball_pid_controller",
                                     "BallPidControllerNode", "BallPidControllerParams"),
    "ball_ddmpc_controller": NodeEntry("tactile_servo.nodes.ball_ddmpc_controller",
                                       "BallDdmpcControllerNode", "BallDdmpcControllerParams"),
    "pad_sim": NodeEntry("sim_bridge.pad.node", "PadSimNode", "PadSimParams"),
    "jacobian_servo": NodeEntry("tactile_servo.nodes.jacobian_servo", "JacobianServoNode",
                                "JacobianServoParams"),
    "pad_teacher": NodeEntry("tactile_servo.nodes.pad_teacher", "PadTeacherNode",
                             "PadTeacherParams"),
    "pad_ik": NodeEntry("tactile_servo.nodes.pad_ik", "PadIkNode", "PadIkParams"),
    "bag_recorder": NodeEntry("tactile_servo.nodes.bag_recorder", "BagRecorderNode",
                              "BagRecorderParams"),
    "bag_replay": NodeEntry("tactile_servo.nodes.bag_replay", "BagReplayNode",
                            "BagReplayParams"),
    "scene_publisher": NodeEntry("tactile_servo.nodes.scene_publisher", "ScenePublisherNode",
                                 "ScenePublisherParams"),
    "tactile_foxglove_bridge": NodeEntry("tactile_servo.nodes.tactile_foxglove_bridge",
                                         "FoxgloveBridgeNode", "FoxgloveBridgeParams"),
}


def node_module(name: str):
    """The node's module (it has ``main()``, its node class and its parameters class)."""
    return importlib.import_module(NODES[name].module)


def node_class(name: str) -> type:
    return getattr(node_module(name), NODES[name].node_class)


def params_class(name: str) -> type:
    return getattr(node_module(name), NODES[name].params_class)
