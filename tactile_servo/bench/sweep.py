"""``tactile-servo bench sweep``: runs per minute of a sweep of ``bottle_pid``, by driver and
worker count, in one invocation.

For each driver (in-process, and with ``--graph`` also the node graph) and each worker count
(1, 2), a fresh sweep of the experiment over the first ``--runs`` scenarios of the training set
(one parameter point) on a local Dask cluster, timed from submission to the last result (the
cluster's start-up excluded); then, for the largest worker count, the same at half the runs, so
that the cost per run at two sizes shows whether it grows linearly (``--graph-runs``: another
size for the graph, whose runs take several times longer; ``--no-in-process``: the graph only).
Prints one row per sweep: runs, workers, wall time, runs per minute, seconds per run, and the speed-up over one worker.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from tqdm import tqdm

from tactile_servo.paths import resolve_config_path
from tactile_servo.run import LAYOUTS
from tactile_servo.spec.scenarios import load_scenario_set
from tactile_servo.studies.dispatch import cluster_client, dispatch, make_tasks
from tactile_servo.spec.arguments import COUNT

__all__ = ["measure", "add_arguments", "main"]


def _timed_sweep(experiment: str, runs: int, workers: int, driver: str, out: Path,
                 layout: str = "processes") -> dict:
    train = load_scenario_set(resolve_config_path("scenarios/bottle_train.yaml"))
    tasks = make_tasks(str(resolve_config_path(experiment)), train.scenarios(runs), [{}], out,
                       driver, 1800.0, layout=layout)
    client, cluster = cluster_client(None, workers)  # the sweep's own cluster (127.0.0.1)
    with cluster, client:
        client.wait_for_workers(workers)
        start = time.monotonic()
        with tqdm(total=len(tasks), unit="run", desc=f"{driver}, {workers} worker(s)",
                  leave=False) as bar:
            rows = dispatch(client, tasks, out, False, bar)
        wall = time.monotonic() - start
    ok = sum(r["status"] == "ok" for r in rows)
    name = driver if driver != "graph" or layout == "processes" else f"graph ({layout})"
    return {"driver": name, "workers": workers, "runs": runs, "ok": ok, "wall_s": wall,
            "runs_per_min": 60.0 * runs / wall, "s_per_run": wall / runs}


def measure(experiment: str, runs: int, graph: bool, graph_runs: int | None = None,
            in_process: bool = True, layout: str = "processes") -> list[dict]:
    rows = []
    sizes = {"in-process": runs, "graph": graph_runs or runs}
    for driver in (["in-process"] if in_process else []) + (["graph"] if graph else []):
        size = sizes[driver]
        for workers, n in ((1, size), (2, size), (2, max(size // 2, 1))):
            with tempfile.TemporaryDirectory() as tmp:
                rows.append(_timed_sweep(experiment, n, workers, driver, Path(tmp), layout))
        one = rows[-3]["runs_per_min"]
        for r in rows[-3:]:
            r["speedup"] = r["runs_per_min"] / one
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--experiment", default="config/experiments/bottle_pid.yaml")
    parser.add_argument("--runs", type=COUNT, default=200, help="runs per sweep (scenarios)")
    parser.add_argument("--graph", action="store_true", help="also with the node graph per run")
    parser.add_argument("--graph-runs", type=COUNT, default=None,
                        help="runs per sweep of the graph (default: --runs)")
    parser.add_argument("--no-in-process", dest="in_process", action="store_false",
                        help="only the graph (with --graph)")
    parser.add_argument("--layout", choices=LAYOUTS, default="processes",
                        help="the graph's layout per run")
    parser.add_argument("--json", help="write the rows to this JSON file")


def main(args: argparse.Namespace) -> int:
    rows = measure(args.experiment, args.runs, args.graph, args.graph_runs, args.in_process,
               args.layout)
    print(f"{'driver':<24} {'workers':>7} {'runs':>5} {'ok':>4} {'wall s':>8} {'runs/min':>9} "
          f"{'s/run':>7} {'speed-up':>8}")
    for r in rows:
        print(f"{r['driver']:<24} {r['workers']:>7} {r['runs']:>5} {r['ok']:>4} "
              f"{r['wall_s']:>8.1f} {r['runs_per_min']:>9.2f} {r['s_per_run']:>7.2f} "
              f"{r['speedup']:>8.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0
