"""What every driver does around a run, whatever runs it (no ROS): the experiment, seed and
duration; the data a run needs made first (its collection run); every node's overrides; the
output folder.
"""
from __future__ import annotations

import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from tactile_servo.core.config import ConfigError
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.experiment import Experiment, load_experiment, parse_sets

__all__ = ["RunPlan", "run_overrides", "collected_data_sets", "clear_output"]

# runs an experiment file into a folder (a driver: tactile_servo.run.run with its options)
Runner = Callable[..., dict]


@dataclass(frozen=True)
class RunPlan:
    """One run of an experiment file: the experiment, its seed and duration (the file's unless
    given)."""

    experiment: Experiment
    seed: int
    duration_s: float

    @classmethod
    def of(cls, path: str | Path, seed: int | None = None,
           duration_s: float | None = None) -> "RunPlan":
        exp = load_experiment(resolve_config_path(path), given=path)
        for name in exp.ignored_shared:
            print(f"warning: {exp.path}: '/**' sets {name.partition('.')[2]!r}, which node "
                  f"'{name.partition('.')[0]}' does not declare: ignored for it",
                  file=sys.stderr)
        return cls(exp, exp.run.seed if seed is None else int(seed),
                   exp.run.duration_s if duration_s is None else float(duration_s))


def run_overrides(exp: Experiment, *, seed: int, duration_s: float, realtime: bool,
                  sets: list[str], bag: Path | None,
                  scheduling: dict[str, dict] | None = None) -> dict[str, dict]:
    """Every node's parameter overrides for one run: sim time for ``sim_time_nodes``; the
    simulator's clock, duration, seed and start-up gate; the recorder's folder; the
    ``scheduling`` (a real-time profile's ``realtime.*`` per node); the file's overrides for the
    clock mode; then the user's ``--set``."""
    run = exp.run
    overrides = {n: {"use_sim_time": True} if n in run.sim_time_nodes else {} for n in exp.nodes}
    overrides[run.simulator].update({
        "clock.mode": "realtime" if realtime else "lockstep",
        "clock.wait_for_command": not realtime, "clock.duration_s": duration_s,
        run.seed_param: seed, "clock.start_when_subscribed": list(run.start_when_subscribed)})
    if run.recorder and bag is not None:
        overrides[run.recorder]["output_dir"] = str(bag)
    for node, params in (scheduling or {}).items():
        overrides[node].update(params)
    mode_sets = run.realtime_sets if realtime else run.lockstep_sets
    for node, params in parse_sets(list(mode_sets) + list(sets), exp).items():
        overrides[node].update(params)
    return overrides


def collected_data_sets(exp: Experiment, out: Path, sets: list[str], runner: Runner,
                        progress: bool, overwrite: bool) -> list[str]:
    """The file ``experiment.collect_param`` names, if it exists: nothing to add. Else the
    collection experiment ``experiment.collect`` runs first into ``out/collect`` (with
    ``runner``, the same driver) and its dataset replaces the parameter."""
    run = exp.run
    if not run.collect:
        return []
    override = [s for s in sets if s.startswith(run.collect_param + "=")]
    name = override[-1].partition("=")[2] if override else exp.param(run.collect_param, "")
    if not isinstance(name, str):
        raise ConfigError(f"{exp.path}: {run.collect_param}", name, "a dataset file's path")
    try:
        if name and resolve_config_path(name).is_file():
            return []
    except FileNotFoundError:
        pass
    print(f"{run.collect_param} {name!r} not found: running the collection experiment "
          f"{run.collect} first", file=sys.stderr)
    collected = runner(run.collect, out / "collect", progress=progress, overwrite=overwrite)
    made = collected.get("dataset") or collected["demonstration"]
    return [f"{run.collect_param}={made['file']}"]


def clear_output(out: Path, bag: Path, overwrite: bool) -> None:
    """A run's output folder ready for a new run: a bag there already is refused unless
    ``overwrite`` (then it goes, with the metrics, report and figures of that run)."""
    if not bag.exists():
        return
    if not overwrite:
        raise FileExistsError(f"{bag} exists: choose a new --out folder or --overwrite")
    shutil.rmtree(bag)  # only what a previous run wrote here
    for old in [out / "metrics.json", out / "report.html", *out.glob("*.png")]:
        old.unlink(missing_ok=True)
