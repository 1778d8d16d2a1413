"""``tactile-servo sweep``: an experiment file over a scenario set and a parameter space, on Dask.

Every (scenario, parameter point) pair is one run: the experiment with the scenario's overrides
and simulation seed (:mod:`tactile_servo.spec.scenarios`) and the point's overrides, in its own
child process (:mod:`tactile_servo.studies.dispatch`), so that a run that crashes takes nothing
else down and a run over its time limit is killed. Runs are Dask tasks: on a ``LocalCluster`` bound
to 127.0.0.1 (one single-threaded worker process per core) by default, or on the cluster at
``--scheduler ADDRESS`` (what dask-jobqueue starts on SLURM/PBS, or Kubernetes). The in-process
pipeline (lockstep, no ROS) is the default driver; ``--graph`` runs the node graph per task,
each in its own ``ROS_DOMAIN_ID`` with localhost discovery (the child reserves one).

Output, under ``DIR``: ``sweep.json`` (the sweep's definition: resuming needs the same one),
``runs/<run id>/`` per run (``result.json``: status ``ok`` / ``error`` / ``timeout``, the error,
the wall time; the run's ``metrics.json`` and plots) and ``sweep.csv``, one row per run: the run
id, the scenario's index, seed and values, the point's parameters, the status and the run's
scalar metrics. A sweep started again on the same ``DIR`` skips the runs that have a
``result.json`` (``--retry-failed``: not those that failed).

Parameter spaces: ``--grid node.param=v1,v2,...`` (each repeated key a factor of the product),
``--random N --space node.param=low:high[:log|:int]`` or ``--space node.param=choice:a,b,c``
(N points drawn from ``--search-seed``), and
``--search bayes --budget RUNS --space ...``: Optuna's ask-and-tell, a batch of trials per round
(one per worker), each trial a point run on every scenario, scored by the objective of
:func:`~tactile_servo.studies.objective.objective` (falls first, then the RMS position error).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tactile_servo.paths import resolve_config_path
from tactile_servo.run import LAYOUTS
from tactile_servo.spec.experiment import load_experiment, parse_sets
from tactile_servo.spec.scenarios import ScenarioSet, load_scenario_set
from tactile_servo.studies.dispatch import cluster_client, dispatch, make_tasks
from tactile_servo.studies.objective import objective
from tactile_servo.studies.records import check_definition, write_csv
from tactile_servo.studies.search import bayes_search
from tactile_servo.studies.spaces import Space, grid_points, parse_grid, parse_space, random_points
from tactile_servo.spec.arguments import COUNT, COUNT_OR_ZERO, SECONDS, SEED, WORKERS

__all__ = ["SweepResult", "run_sweep", "add_arguments", "main"]


@dataclass
class SweepResult:
    rows: list[dict]  # one per run: the task's scenario and point, status, metrics
    csv_path: Path
    points: list[dict]
    scores: list[float] = field(default_factory=list)  # per point (search)


def run_sweep(experiment: str, scenario_set: ScenarioSet, out: str | Path, *,
              count: int | None = None, grid: dict | None = None, space: list[Space] = (),
              random_n: int = 0, search: str = "", budget: int = 0, search_seed: int = 0,
              driver: str = "in-process", timeout_s: float = 600.0, workers: int | None = None,
              scheduler: str | None = None, retry_failed: bool = False,
              progress: bool = True, layout: str = "processes",
              sets: list[str] = (), figures: bool = True,
              start: dict | None = None, effort_weight: float = 0.0) -> SweepResult:
    """The sweep (see the module docstring); returns every run's row. ``sets``
    (``node.param=value``) apply to every run, over the scenario's values; ``figures=False``
    leaves each run's plots and series out (in process); ``start`` (a search): the first
    point to try, one value per dimension of ``space``; ``effort_weight``: the objective's
    (:func:`~tactile_servo.studies.objective.objective`)."""
    out = Path(out)
    experiment = str(resolve_config_path(experiment))
    parse_sets(list(sets), load_experiment(experiment))  # a bad --set fails here, not per run
    scenarios = scenario_set.scenarios(count)
    workers = workers or os.cpu_count() or 1
    definition = {"experiment": experiment, "scenarios": str(scenario_set.path),
                  "count": len(scenarios), "grid": grid or {},
                  "space": [asdict(s) for s in space], "random": random_n, "search": search,
                  "budget": budget, "search_seed": search_seed, "driver": driver}
    if driver == "graph" and layout != "processes":
        definition["layout"] = layout  # (absent for the default: older sweeps still resume)
    if sets:
        definition["sets"] = list(sets)  # (likewise)
    if start:
        definition["start"] = dict(start)  # (likewise)
    if effort_weight:
        definition["effort_weight"] = effort_weight  # (likewise)
    definition = json.loads(json.dumps(definition))  # as sweep.json holds it (tuples: lists)
    check_definition(out, definition)
    client, cluster = cluster_client(scheduler, workers)
    try:
        if search == "bayes":
            rows, points, scores = bayes_search(client, experiment, scenarios, space, budget,
                                          search_seed, out, driver, timeout_s, retry_failed,
                                          len(client.scheduler_info()["workers"]), progress,
                                          layout, tuple(sets), figures, start, effort_weight)
        else:
            points = grid_points(grid or {}) if not random_n else \
                random_points(list(space), random_n, search_seed)
            tasks = make_tasks(experiment, scenarios, points, out, driver, timeout_s,
                               layout=layout, sets=tuple(sets), figures=figures)
            with tqdm(total=len(tasks), unit="run", desc="sweep", disable=not progress) as bar:
                rows = dispatch(client, tasks, out, retry_failed, bar)
            scores = [objective([r for r in rows if r["task"].point["point"] == j],
                                effort_weight) for j in range(len(points))]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    path = out / "sweep.csv"
    write_csv(rows, path)
    return SweepResult(rows, path, points, scores)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiment", help="experiment file (config/experiments/...)")
    parser.add_argument("--scenarios", required=True,
                        help="scenario set (config/scenarios/...)")
    parser.add_argument("--count", type=COUNT, default=None,
                        help="the first K scenarios of the set (default: the set's count)")
    parser.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="a fixed override of every run, over the scenario's values "
                             "(repeatable)")
    parser.add_argument("--grid", action="append", default=[], metavar="NODE.PARAM=V1,V2",
                        help="a factor of the grid (repeat for more)")
    parser.add_argument("--space", action="append", default=[],
                        metavar="NODE.PARAM=LOW:HIGH[:log]",
                        help="a dimension of a random or Bayesian search")
    parser.add_argument("--random", type=COUNT_OR_ZERO, default=0, metavar="N",
                        help="N random points of --space")
    parser.add_argument("--search", choices=("bayes",),
                        help="Optuna's TPE, ask-and-tell, on --space")
    parser.add_argument("--budget", type=COUNT_OR_ZERO, default=0, help="runs the search may spend")
    parser.add_argument("--search-seed", type=SEED, default=0)
    parser.add_argument("--graph", action="store_true",
                        help="run the node graph per task (default: the in-process pipeline)")
    parser.add_argument("--layout", choices=LAYOUTS, default="processes",
                        help="--graph: the graph's layout per run (as tactile-servo experiment "
                             "--layout)")
    parser.add_argument("--timeout", type=SECONDS, default=600.0,
                        help="wall seconds a run may take before it is killed and recorded")
    parser.add_argument("--workers", type=WORKERS, default=None,
                        help="local worker processes (default: one per core)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="an existing Dask scheduler (tcp://host:port) instead of a local "
                             "cluster on 127.0.0.1")
    parser.add_argument("--no-figures", action="store_true",
                        help="leave each run's plots and series out (in process)")
    parser.add_argument("--retry-failed", action="store_true",
                        help="on resume, run again the runs that failed or timed out")
    parser.add_argument("--out", required=True, help="DIR: sweep.csv, sweep.json, runs/<id>/")


def main(args) -> int:
    scenario_set = load_scenario_set(resolve_config_path(args.scenarios))
    try:
        result = run_sweep(args.experiment, scenario_set, args.out, count=args.count,
                           grid=parse_grid(args.grid), space=parse_space(args.space),
                           random_n=args.random, search=args.search or "",
                           budget=args.budget, search_seed=args.search_seed,
                           driver="graph" if args.graph else "in-process",
                           timeout_s=args.timeout, workers=args.workers,
                           scheduler=args.scheduler, retry_failed=args.retry_failed,
                           layout=args.layout, sets=args.set, figures=not args.no_figures)
    except KeyboardInterrupt:
        print("interrupted: start the same command again to resume", file=sys.stderr)
        return 130
    status = {}
    for r in result.rows:
        status[r["status"]] = status.get(r["status"], 0) + 1
    print(f"{len(result.rows)} runs ({', '.join(f'{v} {k}' for k, v in sorted(status.items()))})"
          f"; table: {result.csv_path}")
    if result.scores:
        best = int(np.argmin(result.scores))
        print(f"best point {best}: {result.points[best]} (objective {result.scores[best]:.6g}: "
              f"falls first, then the mean RMS position error [m])")
    return 0
