"""A sweep's runs as Dask tasks, each in its own child process (no ROS in this process).

A run (:class:`RunTask`) is ``python -m tactile_servo.studies.sweep_run TASK_JSON``: a run that
crashes takes nothing else down, and one over its time limit is killed with its process group
(:func:`execute`). :func:`dispatch` runs the tasks on a cluster, skipping those that have a
``result.json`` already (resume).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from tactile_servo.spec.scenarios import Scenario, value_text

__all__ = ["RunTask", "execute", "make_tasks", "cluster_client", "dispatch"]


@dataclass(frozen=True)
class RunTask:
    """One run of a sweep, everything its child process needs (JSON-serialisable)."""

    run_id: str
    experiment: str
    seed: int
    sets: tuple[str, ...]
    out: str
    driver: str = "in-process"  # or graph
    timeout_s: float = 600.0
    scenario: dict = field(default_factory=dict)  # index, seed, values: for the table
    point: dict = field(default_factory=dict)  # the parameters: for the table
    layout: str = "processes"  # the graph's (tactile-servo experiment --layout)
    figures: bool = True  # the run's plots (in process: False leaves them out)
    duration_s: float | None = None  # sim seconds (None: the experiment file's)


def execute(task: RunTask) -> dict:
    """Run ``task`` in a child process; its result (also written to ``out/result.json``):
    status ``ok`` with the metrics, ``error`` with the child's error, or ``timeout`` (killed
    after ``timeout_s``)."""
    out = Path(task.out)
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)  # a graph run reserves its own
    start = time.monotonic()
    with open(out / "run.log", "wb") as log:
        proc = subprocess.Popen([sys.executable, "-m", "tactile_servo.studies.sweep_run",
                                 json.dumps(asdict(task))], stdout=log,
                                stderr=subprocess.STDOUT, env=env, start_new_session=True)
        try:
            code = proc.wait(timeout=task.timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # the run and any node processes it started
            proc.wait()
            code = None
    wall = time.monotonic() - start
    result: dict[str, Any] = {"run_id": task.run_id, "wall_s": wall}
    metrics_file, error_file = out / "metrics.json", out / "error.txt"
    if code is None:
        result.update(status="timeout", error=f"killed after {task.timeout_s:g} s")
    elif code == 0 and metrics_file.is_file():
        result.update(status="ok", metrics=json.loads(metrics_file.read_text()))
    else:
        text = error_file.read_text() if error_file.is_file() else \
            (out / "run.log").read_text(errors="replace")[-2000:]
        result.update(status="error", error=f"exit code {code}: {text.strip()}")
    (out / "result.json").write_text(json.dumps(result, indent=2))
    return result


def make_tasks(experiment: str, scenarios: list[Scenario], points: list[dict], out: Path,
               driver: str, timeout_s: float, first_point: int = 0,
               layout: str = "processes", sets: tuple[str, ...] = (),
               figures: bool = True) -> list[RunTask]:
    """Every (point, scenario) run; a run's overrides are the scenario's, then ``sets`` (the
    same for every run: the sweep's fixed ``--set``), then the point's (later ones win)."""
    tasks = []
    for j, point in enumerate(points, start=first_point):
        for sc in scenarios:
            run_id = f"{sc.id}-p{j:04d}"
            run_sets = (tuple(sc.sets()) + tuple(sets)
                        + tuple(f"{k}={value_text(v)}" for k, v in point.items()))
            tasks.append(RunTask(run_id, experiment, sc.sim_seed, run_sets,
                                 str(out / "runs" / run_id),
                                 driver, timeout_s,
                                 {"index": sc.index, "sim_seed": sc.sim_seed, **sc.values},
                                 {"point": j, **point}, layout, figures))
    return tasks


def cluster_client(scheduler: str | None, workers: int):
    """(client, cluster): of the Dask scheduler at ``scheduler``, or of a local cluster of
    ``workers`` single-threaded processes bound to 127.0.0.1 (cluster None for a remote one)."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None)
    return Client(cluster), cluster


def dispatch(client, tasks: list[RunTask], out: Path, retry_failed: bool, bar) -> list[dict]:
    """Results of ``tasks`` (in task order): finished ones from disk, the rest on the cluster."""
    from dask.distributed import as_completed

    results: dict[str, dict] = {}
    todo = []
    for t in tasks:
        f = Path(t.out) / "result.json"
        if f.is_file():
            r = json.loads(f.read_text())
            if r["status"] == "ok" or not retry_failed:
                results[t.run_id] = r
                bar.update(1)
                continue
        todo.append(t)
    futures = {client.submit(execute, t, key=f"run-{t.run_id}-{time.time_ns()}", pure=False): t
               for t in todo}
    for future in as_completed(futures):
        t = futures[future]
        try:
            results[t.run_id] = future.result()
        except Exception as exc:  # the worker itself died: recorded, the sweep goes on
            results[t.run_id] = {"run_id": t.run_id, "status": "error",
                                 "error": f"task failed on the cluster: {exc!r}", "wall_s": 0.0}
        bar.update(1)
    return [{"task": t, **results[t.run_id]} for t in tasks]
