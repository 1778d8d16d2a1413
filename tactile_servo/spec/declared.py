"""Which parameters each node declares, known before any node starts (no ROS import).

The source is the node's documented parameter file ``config/<node>.yaml`` (generated from its
parameter class by ``tactile-servo params <node>``; a test keeps the two equal). A runner checks
every ``--set`` and every section of an experiment file against it, so a typo is refused in one
line before a process starts, and the in-process driver, which never asks ROS, refuses it too.
"""
from __future__ import annotations

import difflib
import functools

import yaml

from tactile_servo.core.config import ConfigError, flatten, is_wildcard_section
from tactile_servo.paths import config_dir
from tactile_servo.ros.realtime import PREFIX as REALTIME_PREFIX
from tactile_servo.ros.realtime import RealtimeConfig

__all__ = ["declared_parameters", "parameter_defaults", "check_declared", "is_declared",
           "is_wildcard_section", "ROS_PARAMETERS"]

# declared by rclpy itself on every node (use_sim_time) or per subscription (qos_overrides), and
# by the entry point on every node of this package (its process's scheduling, realtime.*)
ROS_PARAMETERS = ("use_sim_time", "start_type_description_service",
                  *(REALTIME_PREFIX + i.name for i in flatten(RealtimeConfig)))
ROS_PREFIXES = ("qos_overrides.",)


def declared_parameters(node: str) -> frozenset[str]:
    """Dotted names of the parameters ``node`` declares (its class's fields)."""
    return frozenset(parameter_defaults(node))


@functools.lru_cache(maxsize=None)
def parameter_defaults(node: str) -> dict:
    """Dotted name -> default value of every parameter ``node`` declares."""
    path = config_dir() / f"{node}.yaml"
    if not path.is_file():
        raise ConfigError(f"node '{node}'", node, f"a node of tactile_servo (no {path})")
    doc = yaml.safe_load(path.read_text())
    defaults: dict = {}

    def walk(tree: dict, prefix: str) -> None:
        for key, value in tree.items():
            if isinstance(value, dict):
                walk(value, f"{prefix}{key}.")
            else:
                defaults[prefix + key] = value

    walk(doc[node]["ros__parameters"], "")
    return defaults


def is_declared(node: str, name: str) -> bool:
    """Whether ``node`` declares parameter ``name`` (its own, or one rclpy declares)."""
    return (name in declared_parameters(node) or name in ROS_PARAMETERS
            or name.startswith(ROS_PREFIXES))


def check_declared(node: str, values: dict, where: str) -> None:
    """ConfigError naming the first parameter of ``values`` (dotted name -> value) that
    ``node`` does not declare, with the declared names closest to it; ``where`` says where it
    was given (a file, ``--set``)."""
    for name, value in values.items():
        if not is_declared(node, name):
            raise ConfigError(f"{where}{node}.{name}", value,
                              f"a parameter of node '{node}' (unknown{_close(node, name)})")


def _close(node: str, name: str) -> str:
    leaf = name.rsplit(".", 1)[-1]
    known = sorted(declared_parameters(node))
    near = difflib.get_close_matches(name, known, n=3, cutoff=0.6) or [
        k for k in known if k.rsplit(".", 1)[-1] == leaf][:3]
    return f"; did you mean {', '.join(near)}?" if near else ""
