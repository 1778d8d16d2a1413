"""``tactile-servo sweep``: an experiment file over a scenario set and a parameter space, on Dask.

Every (scenario, parameter point) pair is one run: the experiment with the scenario's overrides
and simulation seed (:mod:`tactile_servo.scenarios`) and the point's overrides, in its own child
process (``python -m tactile_servo.sweep_run``), so that a run that crashes takes nothing else
down and a run over its time limit is killed. Runs are Dask tasks: on a ``LocalCluster`` bound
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
:func:`objective` (falls first, then the RMS position error).
"""
from __future__ import annotations

import csv
import itertools
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

from tactile_servo.paths import resolve_config_path
from tactile_servo.scenarios import Scenario, ScenarioSet, load_scenario_set, value_text

__all__ = ["RunTask", "Space", "parse_grid", "parse_space", "expand_point", "grid_points",
           "random_points",
           "execute", "run_sweep", "objective", "SweepResult", "main"]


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
        proc = subprocess.Popen([sys.executable, "-m", "tactile_servo.sweep_run",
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


# -- parameter spaces -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Space:
    """A dimension of a random or Bayesian search: a float range (``log``: uniform in its
    logarithm), ``integer``: the whole numbers of the range, or ``choices``: one of these values.
    ``linked`` (choices only): other parameters set with the choice, one value per choice, e.g.
    the dataset that goes with a control rate."""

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
        """``{param: value}`` and the linked parameters' values for it."""
        out = {self.param: value}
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
    ``node.param=choice:v1,v2,...`` (values in YAML)."""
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


# -- the objective -----------------------------------------------------------------------------------
def objective(rows: list[dict]) -> float:
    """A parameter point's score over its runs, lower is better: the number of falls (and failed
    runs) first; among equal counts, how soon the fallen runs fell (the mean share of their
    duration off the skin, weight 0.5), then the mean RMS position error of the kept runs (over
    0.1 m, capped below 1, weight 0.4999). So a controller that drops the bottle in every run
    is still ranked: the longer it keeps it, the better (before, every such point scored the
    same and the search had nothing to follow)."""
    def fell(r):
        return r["status"] != "ok" or r["metrics"].get("bottle_fell")

    falls = [r for r in rows if fell(r)]
    off = [1.0 if r["status"] != "ok" else
           1.0 - r["metrics"]["time_on_skin_s"] / max(r["metrics"]["duration_s"], 1e-9)
           for r in falls]
    rms = [r["metrics"]["rms_position_error_m"] for r in rows if not fell(r)]
    soon = float(np.mean(off)) if off else 0.0
    error = min(float(np.mean(rms)) / 0.1, 1.0) if rms else 1.0
    return len(falls) + 0.5 * soon + 0.4999 * error


# -- the sweep ---------------------------------------------------------------------------------------
def make_tasks(experiment: str, scenarios: list[Scenario], points: list[dict], out: Path,
               driver: str, timeout_s: float, first_point: int = 0,
               layout: str = "processes") -> list[RunTask]:
    tasks = []
    for j, point in enumerate(points, start=first_point):
        for sc in scenarios:
            run_id = f"{sc.id}-p{j:04d}"
            sets = tuple(sc.sets()) + tuple(f"{k}={value_text(v)}" for k, v in point.items())
            tasks.append(RunTask(run_id, experiment, sc.sim_seed, sets, str(out / "runs" / run_id),
                                 driver, timeout_s,
                                 {"index": sc.index, "sim_seed": sc.sim_seed, **sc.values},
                                 {"point": j, **point}, layout))
    return tasks


@dataclass
class SweepResult:
    rows: list[dict]  # one per run: the task's scenario and point, status, metrics
    csv_path: Path
    points: list[dict]
    scores: list[float] = field(default_factory=list)  # per point (search)


def _client(scheduler: str | None, workers: int):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None)
    return Client(cluster), cluster


def _dispatch(client, tasks: list[RunTask], out: Path, retry_failed: bool, bar) -> list[dict]:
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


SCALAR = (int, float, bool, str, type(None))


def write_csv(rows: list[dict], path: Path) -> None:
    scen_cols, point_cols, metric_cols = [], [], []
    for r in rows:
        for k in r["task"].scenario:
            if k not in scen_cols:
                scen_cols.append(k)
        for k in r["task"].point:
            if k not in point_cols:
                point_cols.append(k)
        for k, v in (r.get("metrics") or {}).items():
            if isinstance(v, SCALAR) and k not in metric_cols:
                metric_cols.append(k)
    header = (["run_id", "status", "error", "wall_s"] + [f"scenario.{k}" for k in scen_cols]
              + [f"param.{k}" for k in point_cols] + metric_cols)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            t, m = r["task"], r.get("metrics") or {}
            w.writerow([t.run_id, r["status"], r.get("error", ""), f"{r['wall_s']:.3f}"]
                       + [_cell(t.scenario.get(k)) for k in scen_cols]
                       + [_cell(t.point.get(k)) for k in point_cols]
                       + [_cell(m.get(k)) for k in metric_cols])


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return str(v)


def _check_definition(out: Path, definition: dict) -> None:
    f = out / "sweep.json"
    if f.is_file():
        old = json.loads(f.read_text())
        if old != definition:
            raise ValueError(f"{out} holds another sweep ({f}): resume needs the same "
                             f"experiment, scenarios, space and driver; choose a new --out")
    out.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps(definition, indent=2))


def run_sweep(experiment: str, scenario_set: ScenarioSet, out: str | Path, *,
              count: int | None = None, grid: dict | None = None, space: list[Space] = (),
              random_n: int = 0, search: str = "", budget: int = 0, search_seed: int = 0,
              driver: str = "in-process", timeout_s: float = 600.0, workers: int | None = None,
              scheduler: str | None = None, retry_failed: bool = False,
              progress: bool = True, layout: str = "processes") -> SweepResult:
    """The sweep (see the module docstring); returns every run's row."""
    from tqdm import tqdm

    out = Path(out)
    experiment = str(resolve_config_path(experiment))
    scenarios = scenario_set.scenarios(count)
    workers = workers or os.cpu_count() or 1
    definition = {"experiment": experiment, "scenarios": str(scenario_set.path),
                  "count": len(scenarios), "grid": grid or {},
                  "space": [asdict(s) for s in space], "random": random_n, "search": search,
                  "budget": budget, "search_seed": search_seed, "driver": driver}
    if driver == "graph" and layout != "processes":
        definition["layout"] = layout  # (absent for the default: older sweeps still resume)
    definition = json.loads(json.dumps(definition))  # as sweep.json holds it (tuples: lists)
    _check_definition(out, definition)
    client, cluster = _client(scheduler, workers)
    try:
        if search == "bayes":
            rows, points, scores = _bayes(client, experiment, scenarios, space, budget,
                                          search_seed, out, driver, timeout_s, retry_failed,
                                          len(client.scheduler_info()["workers"]), progress,
                                          layout)
        else:
            points = grid_points(grid or {}) if not random_n else \
                random_points(list(space), random_n, search_seed)
            tasks = make_tasks(experiment, scenarios, points, out, driver, timeout_s,
                               layout=layout)
            with tqdm(total=len(tasks), unit="run", desc="sweep", disable=not progress) as bar:
                rows = _dispatch(client, tasks, out, retry_failed, bar)
            scores = [objective([r for r in rows if r["task"].point["point"] == j])
                      for j in range(len(points))]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    path = out / "sweep.csv"
    write_csv(rows, path)
    return SweepResult(rows, path, points, scores)


def _bayes(client, experiment, scenarios, space, budget, seed, out, driver, timeout_s,
           retry_failed, batch, progress, layout):
    """Optuna's TPE by ask-and-tell: ``batch`` trials per round, each run on every scenario,
    until ``budget`` runs are spent."""
    import optuna
    from tqdm import tqdm

    if not space:
        raise ValueError("--search bayes needs --space")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize",
                                sampler=optuna.samplers.TPESampler(seed=seed))
    dists = {s.param: optuna.distributions.CategoricalDistribution(s.choices) if s.choices
             else optuna.distributions.IntDistribution(int(s.low), int(s.high)) if s.integer
             else optuna.distributions.FloatDistribution(s.low, s.high, log=s.log)
             for s in space}
    trials_total = max(budget // max(len(scenarios), 1), 1)
    rows, points, scores = [], [], []
    with tqdm(total=trials_total * len(scenarios), unit="run", desc="search",
              disable=not progress) as bar:
        while len(points) < trials_total:
            n = min(batch, trials_total - len(points))
            trials = [study.ask(dists) for _ in range(n)]
            batch_points = [expand_point(space, t.params) for t in trials]
            tasks = make_tasks(experiment, scenarios, batch_points, out, driver, timeout_s,
                               first_point=len(points), layout=layout)
            got = _dispatch(client, tasks, out, retry_failed, bar)
            for k, (trial, point) in enumerate(zip(trials, batch_points)):
                j = len(points) + k
                score = objective([r for r in got if r["task"].point["point"] == j])
                study.tell(trial, score)
                scores.append(score)
            points += batch_points
            rows += got
    return rows, points, scores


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
                           layout=args.layout)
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
