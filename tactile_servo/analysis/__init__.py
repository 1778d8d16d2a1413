"""Reading a run back: one module per scenario, chosen by the experiment's ``analysis.module``.

A scenario module (``tactile_servo.analysis.<module>``) provides

* ``series_from_bag(bag)``: the run's time series, read from a recorded bag with the project's
  message codecs (:mod:`tactile_servo.ros.messages`; the graph runner calls it);
* ``score(series, exp, seed=, duration_s=, wall_time_s=, overrides=)``: ``metrics.json``'s
  dict (``overrides``: the run's parameter overrides per node, so that a ``--set`` is scored as
  it ran);
* ``plot(series, exp, seed, out_dir, overrides)``: the run's figures.

The in-process loop (``sim_bridge.in_process``) builds the same series without a bag, so both
drivers are scored by the same code.
"""
from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

from tactile_servo.experiment_file import Experiment

__all__ = ["scenario_module", "analyse_series", "decoded_messages"]


def decoded_messages(bag: str | Path, wanted: set[str], counts: dict[str, int]):
    """``(topic, message)`` of every message on a ``wanted`` topic of a bag, deserialised with
    the installed message classes, in bag order; ``counts`` gets every topic's message count
    (wanted or not). One pass, for the scenario modules' ``series_from_bag``."""
    from rclpy.serialization import deserialize_message

    from tactile_servo.bag import read_messages

    classes: dict[str, type] = {}
    for m in read_messages(bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
        if m.topic not in wanted:
            continue
        if m.type not in classes:
            pkg, _, name = m.type.replace("/msg/", "/").partition("/")
            classes[m.type] = getattr(importlib.import_module(f"{pkg}.msg"), name)
        yield m.topic, deserialize_message(m.data, classes[m.type])


def scenario_module(exp: Experiment) -> ModuleType:
    return importlib.import_module(f"tactile_servo.analysis.{exp.run.analysis.module}")


def analyse_series(series, exp: Experiment, out: Path | None, *, seed: int, duration_s: float,
                   wall_time_s: float, overrides: dict | None = None) -> dict:
    """Score a run's series (and plot it into ``out`` if given)."""
    module = scenario_module(exp)
    metrics = module.score(series, exp, seed=seed, duration_s=duration_s,
                           wall_time_s=wall_time_s, overrides=overrides or {})
    if out is not None:
        module.plot(series, exp, seed, Path(out), overrides or {})
    return metrics
