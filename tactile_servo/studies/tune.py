"""``tactile-servo tune pid|ddmpc``: both controllers tuned the same way, on the training set.

Each controller's parameters are searched with the same engine (:mod:`tactile_servo.studies.sweep`:
Optuna's TPE, ask-and-tell, the runs on Dask), the same run budget, the same training scenarios
(``config/scenarios/bottle_train.yaml``, the first ``--count``) and the same objective
(:func:`tactile_servo.studies.objective.objective`: falls first, then how soon they fell, then
the mean RMS position error; the command's total variation is reported beside it). The search
spaces (:data:`SPACES`) are the PID's gains, saturation and derivative input, and the DDMPC's
weights and regularisation (its horizon, data length and rate are the paper's; its order is the
dataset's, chosen from the data). ``--set`` fixes parameters of every run, e.g. a skin
calibration to tune at; the tuned file carries them.

Writes, under ``--out DIR``: the sweep (``DIR/sweep.csv`` and the runs), ``DIR/pareto.png`` (RMS
position error against command total variation of every point, its Pareto front marked), and the
tuned experiment file ``config/experiments/tuned/<experiment>_tuned.yaml`` (``--write``; it
extends the experiment with the best point's values) with its record
``config/experiments/tuned/<experiment>_tuned.json`` (set, count, budget, objective, search seed,
the best values and their scores).
"""
from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import yaml

from tactile_servo.core.config import ConfigError
from tactile_servo.paths import config_dir, config_relative, resolve_config_path
from tactile_servo.spec.experiment import load_experiment
from tactile_servo.spec.scenarios import load_scenario_set
from tactile_servo.studies.objective import fell, objective
from tactile_servo.studies.spaces import Space, parse_space
from tactile_servo.studies.sweep import run_sweep
from tactile_servo.spec.arguments import COUNT, NONNEGATIVE, SEED, WORKERS

__all__ = ["SPACES", "DDMPC_SPACE", "EXPERIMENTS", "tune", "main"]

EXPERIMENTS = {"pid": "experiments/bottle_pid.yaml", "ddmpc": "experiments/bottle_ddmpc.yaml",
               "ball_pid": "experiments/ball_pid.yaml",
               "ball_ddmpc": "experiments/ball_ddmpc.yaml"}
# each controller's training set (the first --count of it)
TRAINING = {"pid": "scenarios/bottle_train.yaml", "ddmpc": "scenarios/bottle_train.yaml",
            "ball_pid": "scenarios/ball_train.yaml", "ball_ddmpc": "scenarios/ball_train.yaml"}

# What is searched, on the same budget for both; neither searches the features (one tactile
# velocity for both, the paper's FIR: config/experiments/base/bottle_250hz.yaml). The PID as paper
# 000 describes it (section IV: incremental, high derivative gain, saturation): its gains, its
# output saturation and rate limit, and what its derivative acts on, the features' FIR velocity or the first
# difference of the position (tactile_servo.core.bottle.pid). The DDMPC keeps the paper's
# structure (250 Hz, L = 50, N = 200; the order n from its data:
# tactile_servo.core.bottle.system_order); the paper gives no weights, so its weights and
# regularisation are searched, with the same input limits as the PID's (eq. 8: u in U).
# The DDMPC's weights act on normalised outputs and inputs (core.bottle.ddmpc: input_scale_rad
# 0.01 rad); each range spans the region where the weight moves the law (tactile-servo
# ddmpc-law: the law's change when a weight is multiplied by ten), from negligible to
# dominant, and the input-increment cost (beyond the paper) is searched like the others.
DDMPC_SPACE = ("q_velocity=0.01:10.0:log", "r_input=0.001:1000.0:log",
               "r_input_change=0.01:10000.0:log", "lambda_h=1.0:1000000.0:log",
               "lambda_sigma=100.0:10000000.0:log", "u_max_rad=0.05:0.25",
               # per step at 250 Hz: 0.25 to 2 rad/s, the PID's rate limit range
               "du_max_rad=0.001:0.008:log")
SPACES: dict[str, list[Space]] = {
    "pid": parse_space(["pid_controller.pid.kp=1.0:12.0", "pid_controller.pid.ki=0.0:6.0",
                        "pid_controller.pid.kd=0.1:3.0:log",
                        "pid_controller.pid.alpha_limit_rad=0.05:0.25",
                        "pid_controller.pid.alpha_rate_limit_rad_s=0.25:2.0:log",
                        "pid_controller.pid.derivative_input=choice:velocity,position"]),
    "ddmpc": parse_space([f"ddmpc_controller.controller.ddmpc.{s}" for s in DDMPC_SPACE]),
}
# The ball (two axes): the same spaces, each value shared by both axes (the DDMPC's weights
# act on both position / velocity pairs alike; the PID's two loops get one set of gains).
_BALL_PID = "ball_pid_controller.pid"
SPACES["ball_pid"] = parse_space(
    [f"{_BALL_PID}.along.{k}+{_BALL_PID}.across.{k}={r}" for k, r in (
        ("kp", "1.0:12.0"), ("ki", "0.0:6.0"), ("kd", "0.1:3.0:log"), ("limit_rad", "0.05:0.25"),
        ("rate_limit_rad_s", "0.25:2.0:log"))])
SPACES["ball_ddmpc"] = parse_space(
    [f"ball_ddmpc_controller.controller.ddmpc.{s}" for s in DDMPC_SPACE])


def _pareto(points: np.ndarray) -> np.ndarray:
    """Mask of the points (rows: rms, tv; lower is better) no other point dominates."""
    keep = np.ones(len(points), bool)
    for i, p in enumerate(points):
        keep[i] = not np.any(np.all(points <= p, axis=1) & np.any(points < p, axis=1))
    return keep


def point_summary(rows: list[dict], j: int, effort_weight: float = 0.0) -> dict:
    mine = [r for r in rows if r["task"].point["point"] == j]
    ok = [r["metrics"] for r in mine if r["status"] == "ok"]
    return {"point": j, "runs": len(mine), "failed_runs": len(mine) - len(ok),
            "falls": sum(fell(m) for m in ok),
            "mean_time_on_skin_s": float(np.mean([m["time_on_skin_s"] for m in ok]))
            if ok else None,
            "mean_rms_position_error_m": float(np.mean([m["rms_position_error_m"] for m in ok]))
            if ok else None,
            "mean_command_total_variation_rad": float(np.mean(
                [m["command_total_variation_rad"] for m in ok])) if ok else None,
            "objective": objective(mine, effort_weight)}


def plot_pareto(summaries: list[dict], best: int, title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    clean = [s for s in summaries if s["falls"] == 0 and s["failed_runs"] == 0]
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    fell = [s for s in summaries if s not in clean and s["mean_rms_position_error_m"] is not None]
    if fell:
        ax.scatter([1e3 * s["mean_rms_position_error_m"] for s in fell],
                   [s["mean_command_total_variation_rad"] for s in fell], c="0.7", s=14,
                   label="a fall or a failed run")
    if clean:
        pts = np.array([[s["mean_rms_position_error_m"], s["mean_command_total_variation_rad"]]
                        for s in clean])
        front = _pareto(pts)
        ax.scatter(1e3 * pts[:, 0], pts[:, 1], c="C0", s=16, label="no fall")
        order = np.argsort(pts[front, 0])
        ax.plot(1e3 * pts[front][order, 0], pts[front][order, 1], "C3.-", label="Pareto front")
    b = summaries[best]
    if b["mean_rms_position_error_m"] is not None:
        ax.scatter([1e3 * b["mean_rms_position_error_m"]], [b["mean_command_total_variation_rad"]],
                   marker="*", s=180, c="C2", label="chosen (objective)", zorder=5)
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    ax.set_xscale("log")  # log: a few wild points would squeeze the front into a corner
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("mean RMS position error [mm]")
    ax.set_ylabel("mean command total variation [rad]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def start_point(experiment: str, space: list[Space]) -> dict:
    """The experiment file's own values of the searched parameters, as a first trial; a value
    outside its range is an error naming it (a warm start the search cannot take)."""
    exp = load_experiment(resolve_config_path(experiment))
    point = {}
    for s in space:
        value = exp.param(s.param.split("+")[0])
        inside = value in s.choices if s.choices else (
            isinstance(value, (int, float)) and s.low <= value <= s.high)
        if not inside:
            allowed = s.choices if s.choices else f"[{s.low:g}, {s.high:g}]"
            raise ConfigError(s.param, value, f"inside the search space {allowed} for "
                              "--from-file (change it in the file)")
        point[s.param] = value
    return point


def tune(controller: str, out: str | Path, *, budget: int, count: int, search_seed: int = 0,
         scenarios: str | None = None, workers: int | None = None,
         scheduler: str | None = None, write: bool = False, progress: bool = True,
         sets: list[str] = (), from_file: bool = False, effort_weight: float = 0.0,
         write_to: str | Path | None = None, experiment: str | None = None) -> dict:
    """Tune ``controller``'s experiment (``experiment``: another file of the same controller)
    over its space; ``write_to``: where the tuned file goes (default config/experiments/tuned)."""
    out = Path(out)
    experiment = experiment or EXPERIMENTS[controller]
    scenarios = scenarios or TRAINING[controller]
    train = load_scenario_set(resolve_config_path(scenarios))
    start = start_point(experiment, SPACES[controller]) if from_file else None
    result = run_sweep(experiment, train, out, count=count, space=SPACES[controller],
                       search="bayes", budget=budget, search_seed=search_seed, workers=workers,
                       scheduler=scheduler, progress=progress, sets=list(sets),
                       figures=False,  # the runs are ranked by their metrics
                       start=start, effort_weight=effort_weight)
    summaries = [point_summary(result.rows, j, effort_weight)
                 for j in range(len(result.points))]
    best = int(np.argmin(result.scores))
    name = Path(experiment).stem
    plot_pareto(summaries, best, f"{name}: {len(result.points)} points x {count} training "
                                 f"scenarios", out / "pareto.png")
    record = {"experiment": config_relative(experiment), "controller": controller,
              "scenarios": scenarios,
              "count": count, "budget_runs": budget, "runs": len(result.rows),
              "search": "optuna TPE (ask-and-tell), seed " + str(search_seed)
                        + (", first trial the experiment file's values" if start else ""),
              "space": [asdict(s) for s in SPACES[controller]], "sets": list(sets),
              "objective": "falls (and failed runs) first, then how soon the fallen runs fell, "
                           "then the mean RMS position error of the kept runs"
                           + (f" and, weight {effort_weight:g}, their command's total variation "
                              "per second" if effort_weight else "")
                           + " (tactile_servo.studies.objective); command total variation "
                             "reported",
              "effort_weight": effort_weight,
              "best": {"values": result.points[best], **summaries[best]},
              "points": [{"values": p, **s} for p, s in zip(result.points, summaries)]}
    (out / "tuning.json").write_text(json.dumps(record, indent=2))
    if write:
        folder = Path(write_to) if write_to else config_dir() / "experiments" / "tuned"
        folder.mkdir(parents=True, exist_ok=True)
        fixed = {k: yaml.safe_load(v) for k, _, v in (s.partition("=") for s in sets)}
        write_tuned(folder / f"{name}_tuned.yaml", experiment, {**fixed, **result.points[best]},
                    record)
        (folder / f"{name}_tuned.json").write_text(json.dumps(record, indent=2))
    return record


def write_tuned(path: Path, experiment: str, values: dict, record: dict) -> None:
    """An experiment file that extends ``experiment`` with ``values`` (node.param -> value)."""
    doc: dict = {"experiment": {"ros__parameters": {
        "extends": experiment, "name": path.stem,
        "controller": record["controller"] + "_tuned"}}}
    for dotted, value in values.items():
        node, _, rest = dotted.partition(".")
        branch = doc.setdefault(node, {"ros__parameters": {}})["ros__parameters"]
        *parents, leaf = rest.split(".")
        for key in parents:
            branch = branch.setdefault(key, {})
        branch[leaf] = round(value, 6) if isinstance(value, float) else value
    best = record["best"]
    header = (f"# {path.stem}: {experiment} with the values `tactile-servo tune "
              f"{record['controller']}` found\n# on {record['count']} training scenarios of "
              f"{record['scenarios']}, budget {record['budget_runs']} runs ({record['search']});"
              f"\n# objective: {record['objective']}.\n# Best point: {best['falls']} falls, mean "
              f"time on the skin {best['mean_time_on_skin_s']} s, mean "
              f"RMS {best['mean_rms_position_error_m']}, mean TV "
              f"{best['mean_command_total_variation_rad']}. Record: {path.stem}.json\n")
    path.write_text(header + yaml.safe_dump(doc, sort_keys=False))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("controller", choices=sorted(EXPERIMENTS),
                        help="the controller to tune (its experiment: bottle_<controller>.yaml, "
                             "ball_pid.yaml, ball_ddmpc.yaml)")
    parser.add_argument("--budget", type=COUNT, default=200, help="runs the search may spend")
    parser.add_argument("--count", type=COUNT, default=10, help="training scenarios per point")
    parser.add_argument("--scenarios", default=None,
                        help="training set (default: bottle_train.yaml, ball_train.yaml for "
                             "the ball)")
    parser.add_argument("--search-seed", type=SEED, default=0)
    parser.add_argument("--workers", type=WORKERS, default=None)
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS")
    parser.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="a fixed override of every run (e.g. the skin to tune at), "
                             "written into the tuned file with the best values (repeatable)")
    parser.add_argument("--from-file", action="store_true",
                        help="the first trial is the experiment file's own values (a warm "
                             "start; give it to every controller compared)")
    parser.add_argument("--effort-weight", type=NONNEGATIVE, default=0.0,
                        help="the objective's weight of the command's effort (total variation "
                             "per second) against the RMS position error (default 0: the "
                             "error alone); give both controllers the same")
    parser.add_argument("--write", action="store_true",
                        help="write config/experiments/tuned/<experiment>_tuned.yaml and .json")
    parser.add_argument("--out", required=True)


def main(args) -> int:
    if not args.effort_weight >= 0.0:
        raise ConfigError("--effort-weight", args.effort_weight, ">= 0")
    record = tune(args.controller, args.out, budget=args.budget, count=args.count,
                  search_seed=args.search_seed, scenarios=args.scenarios, workers=args.workers,
                  scheduler=args.scheduler, write=args.write, sets=args.set,
                  from_file=args.from_file, effort_weight=args.effort_weight)
    b = record["best"]
    print(f"best of {len(record['points'])} points ({record['runs']} runs): {b['values']}; "
          f"falls {b['falls']}, mean time on skin {b['mean_time_on_skin_s']} s, mean RMS "
          f"{b['mean_rms_position_error_m']}, mean TV "
          f"{b['mean_command_total_variation_rad']}; {args.out}/tuning.json, pareto.png")
    return 0
