"""``tactile-servo replay BAG --nodes N[,M] [--set node.param=value] --out DIR``: part of the
graph again, on recorded data, in lockstep.

The named nodes (the package's node classes, as ``ros2 run`` starts them) run in this process
with the recorded run's parameters (from the bag's run description) and the ``--set``
overrides. Their inputs (the topics they subscribe to that none of them publishes) are fed
from the bag in its order, and their outputs are recorded. Lockstep: before each input goes
out, the outputs the recording had before it must have come (or ``--answer-timeout`` passed, a
shortfall the report counts), so the nodes see the inputs exactly as paced as in the run, at
any machine speed. With the simulator not among them the loop is open: a controller answers
the recorded features, whatever it commands. A damaged bag is replayed up to where it stops
being readable (``bag_damaged`` in the report). A bag whose input stamps go backwards is refused
(lockstep needs their order); nodes that stop answering (``STALLED_INPUTS`` inputs in a row,
:mod:`tactile_servo.tools.lockstep_feeder`) stop the replay with exit code 1.

Writes ``DIR/bag`` (the original bag with the named nodes' outputs replaced by the new ones and
the description updated, so ``tactile-servo analyze`` reads it), ``DIR/replay.json`` (per
output topic: messages recorded and replayed, how many are equal, the largest difference per
numeric field) and the analysis of the new bag (metrics, figures, report).
"""
from __future__ import annotations

import argparse
import array
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from tactile_servo.analysis.recording import read_description
from tactile_servo.analysis.report import analyze_bag
from tactile_servo.run.processes import isolate_ros_environment
from tactile_servo.spec.experiment import nest_params, parse_sets
from tactile_servo.spec.arguments import SECONDS

__all__ = ["replay_nodes", "message_differences", "add_arguments", "main"]


def _numeric(msg, prefix: str = "") -> dict[str, np.ndarray]:
    """A message's numeric fields by dotted path, flattened (bytes and strings left out)."""
    out: dict[str, np.ndarray] = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        path = f"{prefix}{name}"
        if hasattr(value, "get_fields_and_field_types"):
            out.update(_numeric(value, path + "."))
        elif isinstance(value, (bool, str, bytes)) or (isinstance(value, array.array)
                                                       and value.typecode == "B"):
            continue
        elif isinstance(value, (int, float)):
            out[path] = np.array([float(value)])
        elif isinstance(value, (list, tuple)) and value and hasattr(value[0],
                                                                    "get_fields_and_field_types"):
            for i, item in enumerate(value):
                out.update(_numeric(item, f"{path}[{i}]."))
        elif isinstance(value, (list, tuple, array.array, np.ndarray)):
            try:
                out[path] = np.asarray(value, dtype=float).ravel()
            except (TypeError, ValueError):
                continue  # a list of strings
    return out


def message_differences(recorded: list, replayed: list) -> dict:
    """Recorded against replayed messages of one topic, pair by pair in order: counts, equal
    messages, and per numeric field the largest absolute difference (fields whose shapes
    differ are counted apart)."""
    pairs = list(zip(recorded, replayed))
    worst: dict[str, float] = {}
    for a, b in pairs:
        na, nb = _numeric(a), _numeric(b)
        for path in na.keys() & nb.keys():
            if na[path].shape != nb[path].shape:
                worst[path] = math.inf
                continue
            diff = np.abs(na[path] - nb[path])
            diff[np.isnan(na[path]) & np.isnan(nb[path])] = 0.0  # NaN in both: the same
            if diff.size:
                # NaN on one side only: the difference is NaN, listed first
                d = float(diff.max())
                worst[path] = d if math.isnan(d) else max(worst.get(path, 0.0), d)
    differing = dict(sorted(((k, v) for k, v in worst.items() if v != 0.0),
                            key=lambda kv: (not math.isnan(kv[1]), -kv[1])))
    return {"recorded": len(recorded), "replayed": len(replayed),
            "equal": sum(a == b for a, b in pairs), "max_abs_difference": differing}


def _params_file(exp, overrides: dict[str, dict], names: list[str], path: Path) -> None:
    """The named nodes' parameters (the file's, then ``overrides``) as a ROS parameter file."""
    doc = {}
    for name in names:
        values = {**exp.node_params(name), **overrides.get(name, {})}
        doc[name] = {"ros__parameters": nest_params(values)}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))


def replay_nodes(bag: str | Path, names: list[str], out: str | Path, sets: list[str] = (),
                 answer_timeout_s: float = 2.0, progress: bool = True) -> dict:
    """Run ``names`` on the bag's recorded inputs (see the module docstring); returns the
    comparison (also in ``out/replay.json``)."""
    bag, out = Path(bag), Path(out)
    desc = read_description(bag)
    exp = desc.experiment()
    not_replayable = {exp.run.simulator, exp.run.recorder}
    bad = [n for n in names if n not in exp.nodes or n in not_replayable]
    if bad or not names:
        raise ValueError(f"--nodes {bad or names}: nodes of the recorded experiment but the "
                         f"simulator and the recorder: "
                         f"{[n for n in exp.nodes if n not in not_replayable]}")
    out.mkdir(parents=True, exist_ok=True)
    if (out / "bag").exists():
        raise FileExistsError(f"{out / 'bag'} exists: choose a new --out folder")
    extra = parse_sets(list(sets), exp)
    overrides = {n: {**desc.overrides.get(n, {}), **extra.get(n, {})}
                 for n in {*desc.overrides, *extra}}
    _params_file(exp, overrides, names, out / "replay_params.yaml")
    isolate_ros_environment()
    # rclpy (the ros extra) only where it is used: the command line works without ROS
    from tactile_servo.tools.lockstep_feeder import LockstepFeeder

    # the new bag describes the re-run: the recorded run with these overrides
    with LockstepFeeder(names, out / "replay_params.yaml", bag) as feeder:
        recorded, replayed, shortfalls = feeder.run(
            out / "bag", replace(desc, overrides=overrides), answer_timeout_s, progress)
    report = {"bag": str(bag), "nodes": names, "sets": list(sets),
              "inputs": feeder.inputs, "answer_timeouts": shortfalls,
              "bag_damaged": [d.text() for d in feeder.damage],
              "topics": {t: message_differences(recorded.get(t, []), replayed.get(t, []))
                         for t in feeder.outputs}}
    (out / "replay.json").write_text(json.dumps(report, indent=2, default=str))
    report["metrics"] = analyze_bag(out / "bag", out)
    return report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="a rosbag2 MCAP folder the runner wrote")
    parser.add_argument("--nodes", required=True,
                        help="comma-separated nodes of the recorded experiment (not the "
                             "simulator or the recorder), e.g. tactile_features")
    parser.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="parameter override for a replayed node (YAML value), repeatable")
    parser.add_argument("--out", required=True,
                        help="folder for the new bag, replay.json, report")
    parser.add_argument("--answer-timeout", type=SECONDS, default=2.0, metavar="S",
                        help="longest wait for the outputs an input had in the recording "
                             "(default 2 s)")


def main(args: argparse.Namespace) -> int:
    from tactile_servo.tools.lockstep_feeder import ReplayStalled  # rclpy: replaying needs it

    names = [n for n in args.nodes.split(",") if n]
    t0 = time.monotonic()
    try:
        report = replay_nodes(args.bag, names, args.out, args.set, args.answer_timeout)
    except ReplayStalled as exc:
        print(f"tactile-servo replay: {exc}", file=sys.stderr)
        return 1
    print(f"replayed {', '.join(names)} on {args.bag} in {time.monotonic() - t0:.1f} s "
          f"(inputs: {', '.join(report['inputs'])})")
    for topic, d in report["topics"].items():
        worst = ", ".join(f"{k} {v:.3g}" for k, v in list(d["max_abs_difference"].items())[:3])
        print(f"  {topic}: {d['replayed']} replayed of {d['recorded']} recorded, "
              f"{d['equal']} equal" + (f"; largest differences: {worst}" if worst else ""))
    for text in report["bag_damaged"]:
        print(f"  the bag is damaged: {text}; replayed what comes before", file=sys.stderr)
    if report["answer_timeouts"]:
        print(f"  answers that did not come within {args.answer_timeout:g} s: "
              f"{report['answer_timeouts']}", file=sys.stderr)
    print(f"wrote {Path(args.out) / 'replay.json'}, {Path(args.out) / 'bag'} and its report")
    return 0
