"""Reading a run back: one module per scenario, chosen by the experiment's ``analysis.module``.

A scenario module (``tactile_servo.analysis.<module>``) provides

* ``series_from_bag(bag, info=None)``: the run's time series, read from a recorded bag with the
  project's message codecs (:mod:`tactile_servo.ros.messages`) through
  :func:`decoded_messages`, which fills ``info`` (:class:`BagInfo`) on the way;
* ``score(series, exp, seed=, duration_s=, wall_time_s=, overrides=)``: ``metrics.json``'s
  dict (``overrides``: the run's parameter overrides per node, so that a ``--set`` is scored as
  it ran);
* ``plot(series, exp, seed, out_dir, overrides)``: the run's figures;
* optionally ``report_figures(series, exp, seed, out_dir, overrides)``: more figures for the
  report of ``tactile-servo analyze`` (:mod:`tactile_servo.analysis.report`).

The in-process loop (``sim_bridge.in_process``) builds the same series without a bag, so both
drivers are scored by the same code.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

from tactile_servo.experiment_file import LOOP_SUFFIX, RUNNER_FAULTS, Experiment
from tactile_servo.run_description import DESCRIPTION_TOPIC, DescriptionError, RunDescription

__all__ = ["scenario_module", "analyse_series", "decoded_messages", "BagInfo", "read_description",
           "DIAGNOSTICS_TOPIC"]

DIAGNOSTICS_TOPIC = "/diagnostics"


@dataclass
class BagInfo:
    """What every bag says besides its scenario's series, collected while that is read: message
    counts, the simulator's last loop status (cumulative; ``final`` once its loop ended) and
    the runner's process faults. (The run's description is read first, by
    :func:`read_description`: it says which scenario's series to read.)"""

    counts: dict[str, int] = field(default_factory=dict)
    loop: dict[str, str] = field(default_factory=dict)
    process_faults: list[dict] = field(default_factory=list)

    def take(self, topic: str, msg) -> None:
        if topic == DIAGNOSTICS_TOPIC:
            for status in msg.status:
                values = {kv.key: kv.value for kv in status.values}
                if status.name.endswith(LOOP_SUFFIX):
                    self.loop = values
                elif status.name == RUNNER_FAULTS:
                    self.process_faults.append({"event": values["event"],
                                                "node": values["node"],
                                                "sim_time_s": float(values["sim_time_s"])})


def decoded_messages(bag: str | Path, wanted: set[str], info: BagInfo):
    """``(topic, message)`` of every message on a ``wanted`` topic of a bag, deserialised with
    the installed message classes, in bag order; ``info`` gets every topic's message count
    and what :class:`BagInfo` collects. One pass, for the scenario modules'
    ``series_from_bag``."""
    from rclpy.serialization import deserialize_message

    from tactile_servo.bag import message_class, read_messages

    classes: dict[str, type] = {}
    for m in read_messages(bag):
        info.counts[m.topic] = info.counts.get(m.topic, 0) + 1
        if m.topic not in wanted and m.topic != DIAGNOSTICS_TOPIC:
            continue
        if m.type not in classes:
            classes[m.type] = message_class(m.type)
        msg = deserialize_message(m.data, classes[m.type])
        info.take(m.topic, msg)
        if m.topic in wanted:
            yield m.topic, msg


def read_description(bag: str | Path) -> RunDescription:
    """The run description among a bag's first messages (DescriptionError if it has none)."""
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    from tactile_servo.bag import read_messages

    for m in read_messages(bag):
        if m.topic == DESCRIPTION_TOPIC:
            return RunDescription.from_yaml(deserialize_message(m.data, String).data, bag)
    raise DescriptionError(f"{bag}: no {DESCRIPTION_TOPIC} (recorded before the runner "
                           f"published one?): give the experiment with --experiment")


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
