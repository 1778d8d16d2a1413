"""The abacus-like objects of paper 001 (Fig. 4) as parameter files (no ROS, no PyBullet).

An object file (``config/objects/*.yaml``, ``object: ros__parameters: ...``) holds a body (a box
whose top face is at z = 0, in the world frame, which is the pad robot's base frame) and a
pattern of bumps along y, each a list of the same length: kind (``sphere``: a bead,
``cylinder``: a disc lying across the object, ``box``: a ridge), position along y, size
(radius, or half the ridge's width along y) and height above the body's top. The simulator
builds it in PyBullet (:mod:`sim_bridge.pad.world`), the scene publisher draws it.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from tactile_servo.core.config import ConfigError, from_flat, param
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.experiment import flatten_params

__all__ = ["ObjectConfig", "load_object", "KINDS"]

KINDS = ("sphere", "cylinder", "box")


@dataclass
class ObjectConfig:
    name: str = param("object", "the object's name (plots, metrics)")
    body_length_m: float = param(0.25, "the body's length along y", unit="m", low=0.01, high=2.0)
    body_width_m: float = param(0.04, "the body's width along x", unit="m", low=0.005, high=1.0)
    body_height_m: float = param(0.02, "the body's height (its top is at z = 0)", unit="m",
                                 low=0.001, high=1.0)
    body_start_y_m: float = param(-0.03, "where the body begins along y", unit="m", low=-1.0,
                                  high=1.0)
    kinds: list[str] = param([], "each bump's kind: sphere (bead), cylinder (a disc across x), "
                             "box (a ridge across x)")
    positions_y_m: list[float] = param([], "each bump's centre along y", unit="m", low=-1.0,
                                       high=2.0)
    sizes_m: list[float] = param([], "each bump's radius (sphere, cylinder) or half width along "
                                 "y (box)", unit="m", low=0.0005, high=0.1)
    heights_m: list[float] = param([], "each bump's height above the body's top", unit="m",
                                   low=0.0002, high=0.1)
    friction: float = param(0.3, "lateral friction of the object's surface", low=0.0, high=5.0)

    def check(self):
        n = len(self.kinds)
        for name in ("positions_y_m", "sizes_m", "heights_m"):
            if len(getattr(self, name)) != n:
                raise ConfigError(name, getattr(self, name), f"{n} values, one per bump "
                                                             f"(kinds has {n})")
        bad = [k for k in self.kinds if k not in KINDS]
        if bad:
            raise ConfigError("kinds", self.kinds, f"each one of {KINDS}")
        for i, (kind, size, height) in enumerate(zip(self.kinds, self.sizes_m, self.heights_m)):
            if kind in ("sphere", "cylinder") and height > 2 * size:
                raise ConfigError(f"heights_m[{i}]", height, f"at most the {kind}'s diameter "
                                                             f"{2 * size:g} m")


def load_object(path: str | Path) -> ObjectConfig:
    """An object file (``object: ros__parameters: ...``, relative paths: config/)."""
    path = resolve_config_path(path)
    try:
        doc = yaml.safe_load(Path(path).read_text())
        section = flatten_params(doc["object"]["ros__parameters"])
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise ConfigError("object_file", str(path), f"a readable object file ({exc})") from exc
    try:
        return from_flat(ObjectConfig, section)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc.name}", exc.value, exc.allowed) from exc
