"""Scenario sets: what varies between the runs of a sweep, drawn from a seed. No ROS.

A scenario set file (``config/scenarios/*.yaml``) says which node parameters vary and how; scenario
``k`` of a set is drawn from ``numpy.random.SeedSequence([set seed, k])``, so any scenario can be
drawn again on its own (and on any machine) from the file alone. Every scenario is a list of
``node.param=value`` overrides plus the simulation seed (the sensor noise), as the runner's
``--set`` and ``--seed`` take them::

    scenarios:
      name: bottle_train
      seed: 1                        # the set's draws
      sim_seeds: [100000, 199999]    # each scenario's simulation seed, drawn in this range
      count: 200                     # the default --count
      draws:                         # node.param: {uniform: [low, high]} | {choice: [a, b, ...]}
        bottle_sim.sim.world.bottle.mass_kg: {uniform: [0.35, 0.65]}
        # a list parameter, each element over its own range: {uniform: [[lows], [highs]]}
      pushes:                        # optional: pushes on the bottle (paper 000, Fig. 9)
        param: bottle_sim.sim.world.disturbance   # its times_s and impulses_n_s are set
        count: [1, 3]                # pushes per run (both ends included)
        window_s: [3.0, 17.0]        # when they may come
        min_gap_s: 4.0               # apart at least this
        impulse_n_s: [0.01, 0.045]   # size, either sign
        directions: along            # along (the bottle: +-x) or plane (the ball: any way on
                                     # the skin, <param>.impulses_x_n_s / _y_n_s are set)

**Disjoint sets by construction**: each set draws its scenarios' simulation seeds from its own
range (``sim_seeds``); two sets whose ranges do not overlap can share no scenario, whatever
their draws (a test checks the shipped training and evaluation sets).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tactile_servo.core.config import ConfigError

__all__ = ["Draw", "PushDraws", "ScenarioSet", "Scenario", "load_scenario_set"]


def value_text(value: Any) -> str:
    """``value`` as the YAML text a ``--set node.param=value`` override takes."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


@dataclass(frozen=True)
class Draw:
    """One varying parameter: ``uniform`` over [low, high] or a ``choice`` among values."""

    param: str
    kind: str  # uniform | choice
    values: tuple

    def sample(self, rng: np.random.Generator) -> Any:
        if self.kind == "uniform":
            low, high = self.values
            if isinstance(low, tuple):  # a list parameter: each element over its own range
                return [round(float(v), 9) for v in rng.uniform(low, high)]
            return float(rng.uniform(low, high))
        return self.values[int(rng.integers(len(self.values)))]


PUSH_DIRECTIONS = ("along", "plane")


@dataclass(frozen=True)
class PushDraws:
    param: str  # the disturbance config: <param>.times_s and <param>.impulses_n_s are set
    count: tuple[int, int]
    window_s: tuple[float, float]
    min_gap_s: float
    impulse_n_s: tuple[float, float]
    directions: str = "along"  # along: +-x (impulses_n_s); plane: any way (impulses_x/y_n_s)

    def values(self, rng: np.random.Generator) -> dict[str, list[float]]:
        """The drawn pushes as the disturbance config's parameters (``<param>.<field>``)."""
        if self.directions == "along":
            times, impulses = self.sample(rng)
            return {f"{self.param}.times_s": times, f"{self.param}.impulses_n_s": impulses}
        times, sizes = self.sample(rng)
        n = len(times)
        # directions spread round the circle from a random start, each within a quarter of
        # its share of it: n >= 2 pushes point in different directions
        share = 2.0 * math.pi / max(n, 1)
        angles = rng.uniform(0.0, 2.0 * math.pi) + share * np.arange(n) + \
            rng.uniform(-0.25 * share, 0.25 * share, n)
        size = np.abs(sizes)
        return {f"{self.param}.times_s": times,
                f"{self.param}.impulses_x_n_s": [round(float(v), 6)
                                                 for v in size * np.cos(angles)],
                f"{self.param}.impulses_y_n_s": [round(float(v), 6)
                                                 for v in size * np.sin(angles)]}

    def sample(self, rng: np.random.Generator) -> tuple[list[float], list[float]]:
        """Push times (sorted, at least ``min_gap_s`` apart, in the window) and impulses (sizes
        uniform in ``impulse_n_s``, signs at random)."""
        n = int(rng.integers(self.count[0], self.count[1] + 1))
        lo, hi = self.window_s
        slack = (hi - lo) - (n - 1) * self.min_gap_s  # spread the gaps' remainder at random
        offsets = np.sort(rng.uniform(0.0, slack, n)) if n else np.zeros(0)
        times = [round(float(lo + o + i * self.min_gap_s), 6) for i, o in enumerate(offsets)]
        sizes = rng.uniform(*self.impulse_n_s, n)
        signs = rng.choice([-1.0, 1.0], n)
        return times, [round(float(s * v), 6) for s, v in zip(signs, sizes)]


@dataclass(frozen=True)
class Scenario:
    set_name: str
    index: int
    sim_seed: int
    values: dict[str, Any]  # node.param -> value (pushes as <param>.times_s / .impulses_n_s)

    @property
    def id(self) -> str:
        return f"{self.set_name}-{self.index:05d}"

    def sets(self) -> list[str]:
        """The overrides as ``node.param=value`` (YAML values, what ``--set`` takes)."""
        return [f"{k}={value_text(v)}" for k, v in self.values.items()]


@dataclass
class ScenarioSet:
    name: str
    seed: int
    sim_seeds: tuple[int, int]
    count: int
    draws: list[Draw] = field(default_factory=list)
    pushes: PushDraws | None = None
    path: Path | None = None

    def scenario(self, index: int) -> Scenario:
        """Scenario ``index``: the same values every time (its own seed sequence)."""
        if index < 0:
            raise ValueError(f"scenario index {index} < 0")
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, index]))
        sim_seed = int(rng.integers(self.sim_seeds[0], self.sim_seeds[1] + 1))
        values: dict[str, Any] = {d.param: d.sample(rng) for d in self.draws}
        if self.pushes is not None:
            values.update(self.pushes.values(rng))
        return Scenario(self.name, index, sim_seed, values)

    def scenarios(self, count: int | None = None) -> list[Scenario]:
        return [self.scenario(k) for k in range(self.count if count is None else count)]


def _pair(where: str, value, kind=float) -> tuple:
    if not (isinstance(value, (list, tuple)) and len(value) == 2):
        raise ConfigError(where, value, "[low, high]")
    low, high = (kind(v) for v in value)
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise ConfigError(where, value, "finite [low, high] with low <= high")
    return low, high


def _uniform_range(where: str, value) -> tuple:
    """[low, high] of numbers, or of equal-length lists (a list parameter drawn per element)."""
    if isinstance(value, (list, tuple)) and len(value) == 2 and all(
            isinstance(v, (list, tuple)) for v in value):
        low, high = value
        if len(low) != len(high) or not low:
            raise ConfigError(where, value, "[[lows], [highs]] of the same length")
        pairs = [_pair(where, [a, b]) for a, b in zip(low, high)]
        return tuple(a for a, _ in pairs), tuple(b for _, b in pairs)
    return _pair(where, value)


def _node_param(where: str, name: str) -> str:
    node, dot, rest = str(name).partition(".")
    if not (node and dot and rest):
        raise ConfigError(where, name, "node.param")
    return str(name)


def load_scenario_set(path: str | Path) -> ScenarioSet:
    """A scenario set file; ConfigError names the field that is wrong."""
    path = Path(path)
    doc = yaml.safe_load(path.read_text())
    if not isinstance(doc, dict) or not isinstance(doc.get("scenarios"), dict):
        raise ConfigError(f"{path}: scenarios", None, "a 'scenarios:' section")
    d = doc["scenarios"]
    where = f"{path}: scenarios"
    known = {"name", "seed", "sim_seeds", "count", "draws", "pushes"}
    unknown = sorted(set(d) - known)
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}", d[unknown[0]], f"one of {sorted(known)}")
    name = d.get("name")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where}.name", name, "a non-empty string")
    seed, count = d.get("seed"), d.get("count", 100)
    for key, v in (("seed", seed), ("count", count)):
        if not isinstance(v, int) or isinstance(v, bool) or v < 0:
            raise ConfigError(f"{where}.{key}", v, "an integer >= 0")
    sim_seeds = _pair(f"{where}.sim_seeds", d.get("sim_seeds"), int)
    if sim_seeds[0] < 0 or sim_seeds[1] > 2**31 - 1:
        raise ConfigError(f"{where}.sim_seeds", d.get("sim_seeds"), "within [0, 2^31 - 1]")
    draws = []
    for param, spec in (d.get("draws") or {}).items():
        w = f"{where}.draws.{param}"
        _node_param(w, param)
        if not (isinstance(spec, dict) and len(spec) == 1 and next(iter(spec)) in
                ("uniform", "choice")):
            raise ConfigError(w, spec, "{uniform: [low, high]} or {choice: [values]}")
        kind, values = next(iter(spec.items()))
        if kind == "uniform":
            draws.append(Draw(param, kind, _uniform_range(f"{w}.uniform", values)))
        else:
            if not isinstance(values, list) or not values:
                raise ConfigError(f"{w}.choice", values, "a non-empty list")
            draws.append(Draw(param, kind, tuple(values)))
    pushes = None
    if d.get("pushes") is not None:
        p = d["pushes"]
        w = f"{where}.pushes"
        if not isinstance(p, dict):
            raise ConfigError(w, p, "a mapping")
        c = _pair(f"{w}.count", p.get("count"), int)
        window = _pair(f"{w}.window_s", p.get("window_s"))
        gap = p.get("min_gap_s", 0.0)
        if not isinstance(gap, (int, float)) or gap < 0:
            raise ConfigError(f"{w}.min_gap_s", gap, "a number >= 0")
        if c[0] < 0 or (c[1] - 1) * gap > window[1] - window[0]:
            raise ConfigError(f"{w}.count", p.get("count"), f"counts >= 0 whose pushes fit "
                                                            f"{gap} s apart in the window")
        directions = p.get("directions", "along")
        if directions not in PUSH_DIRECTIONS:
            raise ConfigError(f"{w}.directions", directions, f"one of {list(PUSH_DIRECTIONS)}")
        pushes = PushDraws(_node_param(f"{w}.param", p.get("param", "")), c, window,
                           float(gap), _pair(f"{w}.impulse_n_s", p.get("impulse_n_s")),
                           directions)
    return ScenarioSet(name, seed, sim_seeds, count, draws, pushes, path)
