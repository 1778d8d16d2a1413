"""Parameter spaces of a sweep (no ROS): a grid (``node.param=v1,v2``), or the dimensions of a
random or Bayesian search (``node.param=low:high[:log|:int]``, ``node.param=choice:a,b``)."""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np
import yaml

__all__ = ["Space", "parse_grid", "parse_space", "expand_point", "grid_points", "random_points"]


@dataclass(frozen=True)
class Space:
    """A dimension of a random or Bayesian search: a float range (``log``: uniform in its
    logarithm), ``integer``: the whole numbers of the range, or ``choices``: one of these values.
    ``linked`` (choices only): other parameters set with the choice, one value per choice, e.g.
    the dataset that goes with a control rate. A ``param`` of several names joined by ``+``
    (``a.x+a.y``) is one dimension that sets all of them to its value (the ball's two loops
    tuned with one set of gains)."""

    param: str
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    integer: bool = False
    choices: tuple = ()
    linked: tuple[tuple[str, tuple], ...] = ()  # (param, (value per choice)), ...

    def __post_init__(self):
        for param, values in self.linked:
            if len(values) != len(self.choices):
                raise ValueError(f"space {self.param}: linked {param} needs one value per "
                                 f"choice ({len(self.choices)})")

    def point_values(self, value) -> dict:
        """``{param: value}`` (each of a ``+``-joined param) and the linked parameters' values."""
        out = {name: value for name in self.param.split("+")}
        if self.choices:
            k = self.choices.index(value)
            out.update({param: values[k] for param, values in self.linked})
        return out


def parse_grid(items: Iterable[str]) -> dict[str, list]:
    """``node.param=v1,v2`` -> {param: [values]} (values in YAML)."""
    grid: dict[str, list] = {}
    for item in items:
        key, sep, values = item.partition("=")
        if not sep or "." not in key or not values:
            raise ValueError(f"--grid {item}: node.param=v1,v2,...")
        grid[key] = [yaml.safe_load(v) for v in _split_values(values)]
    return grid


def _split_values(text: str) -> list[str]:
    """Split at commas outside brackets (a value may be a list: [1,2])."""
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "["
        depth -= ch == "]"
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return out + [cur]


def parse_space(items: Iterable[str]) -> list[Space]:
    """``node.param=low:high`` with an optional ``:log`` or ``:int``, or
    ``node.param=choice:v1,v2,...`` (values in YAML); ``node.a+node.b=...`` sets both."""
    out = []
    for item in items:
        key, sep, rng = item.partition("=")
        if sep and "." in key and rng.startswith("choice:"):
            values = tuple(yaml.safe_load(v) for v in _split_values(rng[len("choice:"):]))
            if len(values) < 2 or len(set(map(repr, values))) != len(values):
                raise ValueError(f"--space {item}: choice: at least two different values")
            out.append(Space(key, choices=values))
            continue
        parts = rng.split(":")
        if not sep or "." not in key or len(parts) not in (2, 3) or \
                (len(parts) == 3 and parts[2] not in ("log", "int")):
            raise ValueError(f"--space {item}: node.param=low:high[:log|:int] or "
                             f"node.param=choice:v1,v2,...")
        low, high = float(parts[0]), float(parts[1])
        log, integer = parts[2:] == ["log"], parts[2:] == ["int"]
        if not (low < high) or (log and low <= 0) or (integer and not (low.is_integer()
                                                                       and high.is_integer())):
            raise ValueError(f"--space {item}: low < high (> 0 for log, whole for int)")
        out.append(Space(key, low, high, log, integer))
    return out


def expand_point(space: Iterable[Space], values: dict) -> dict:
    """A point's overrides: each dimension's value and what is linked to it."""
    out: dict = {}
    for s in space:
        out.update(s.point_values(values[s.param]))
    return out


def grid_points(grid: dict[str, list]) -> list[dict]:
    if not grid:
        return [{}]
    return [dict(zip(grid, values)) for values in itertools.product(*grid.values())]


def random_points(space: list[Space], n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    points = []
    for _ in range(n):
        p = {}
        for s in space:
            u = rng.uniform()
            if s.choices:
                p[s.param] = s.choices[int(u * len(s.choices))]
            elif s.integer:
                p[s.param] = int(rng.integers(int(s.low), int(s.high) + 1))
            else:
                p[s.param] = float(math.exp(math.log(s.low) + u * (math.log(s.high)
                                                                   - math.log(s.low)))
                                   if s.log else s.low + u * (s.high - s.low))
        points.append(expand_point(space, p))
    return points
