"""Experiment files: one ROS 2 parameter file for every node of a run, plus the run itself.

An experiment file holds a ``<node>: ros__parameters:`` section per node (so each node can be
started with ``--params-file`` on it directly, ``ros2 run`` style) and an
``experiment: ros__parameters:`` section that no node reads (no node has that name; the ROS
parameter file format needs the ``ros__parameters`` key): the name, controller, duration,
default seed, which nodes to start and how to score the run. No ROS import.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tactile_servo.core.config import ConfigError, from_flat

__all__ = ["Experiment", "load_experiment", "flatten_params"]


def flatten_params(tree: dict, prefix: str = "") -> dict[str, Any]:
    """Nested parameter dicts -> dotted names (what ROS does with a params file)."""
    out = {}
    for key, value in (tree or {}).items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_params(value, name + "."))
        else:
            out[name] = value
    return out


@dataclass
class Experiment:
    path: Path
    name: str
    controller: str
    duration_s: float
    seed: int
    nodes: list[str]
    settling_band_m: float
    params: dict[str, dict[str, Any]] = field(default_factory=dict)  # node -> dotted -> value
    # a collection run: how to cut the DDMPC dataset from its bag (tactile_servo.dataset)
    dataset: dict[str, Any] = field(default_factory=dict)
    # a DDMPC run: the collection experiment to run first when its dataset file is missing
    collect: str = ""

    def node_params(self, node: str, strip: str = "") -> dict[str, Any]:
        """Dotted parameters of ``node``; with ``strip``, only those under that prefix, without it."""
        p = self.params.get(node, {})
        if not strip:
            return dict(p)
        return {k[len(strip):]: v for k, v in p.items() if k.startswith(strip)}

    def config(self, node: str, cls: type, strip: str = ""):
        """A validated config dataclass from a node's section (ConfigError names the file)."""
        try:
            return from_flat(cls, self.node_params(node, strip))
        except ConfigError as exc:
            raise ConfigError(f"{self.path}: {node}.{strip}{exc.name}", exc.value,
                              exc.allowed) from exc


def load_experiment(path: str | Path) -> Experiment:
    path = Path(path)
    doc = yaml.safe_load(path.read_text())
    if not isinstance(doc, dict) or "experiment" not in doc:
        raise ConfigError(f"{path}: experiment", None, "an 'experiment:' section")
    run = (doc["experiment"] or {}).get("ros__parameters", {})
    for key in ("name", "controller", "duration_s", "nodes"):
        if key not in run:
            raise ConfigError(f"{path}: experiment.{key}", None, "a value")
    params = {node: flatten_params((section or {}).get("ros__parameters", {}))
              for node, section in doc.items() if node != "experiment"}
    unknown = [n for n in params if n not in run["nodes"]]
    if unknown:
        raise ConfigError(f"{path}: {unknown[0]}", None,
                          f"a node listed in experiment.nodes {run['nodes']}")
    return Experiment(path, str(run["name"]), str(run["controller"]), float(run["duration_s"]),
                      int(run.get("seed", 1)), list(run["nodes"]),
                      float(run.get("settling_band_m", 0.005)), params,
                      dict(run.get("dataset", {}) or {}), str(run.get("collect", "")))
