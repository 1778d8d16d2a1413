"""``tactile-servo compare A.yaml B.yaml --seeds 1,2,3,4,5 --out DIR``: the papers' comparisons.

Bottle experiments (paper 000, section IV; below); pad experiments (paper 001: the experiments'
``analysis.module`` is ``pad``) get a table with one row per run (steps matched, failed step, time
to complete, NCC at the switches, path error, contact force; ``DIR/comparison.md``) and the
desired step over time of every run (``DIR/steps.png``). Ball experiments (two-dimensional
servoing, ``analysis.module: ball``) get the ball's table (runs kept, distance from the set
point, both commands' total variation) and ``DIR/trajectory_<experiment>.png``, the contact
point's path of every run on the skin's outline. The experiments compared must share their
analysis module.

Runs every experiment on every seed (same noise, same pushes: the seed and the experiment files'
scenario are the same), keeps each run in ``DIR/<experiment name>/seed-<k>/`` (metrics.json, bag,
plots), then writes ``DIR/comparison.md`` and ``DIR/comparison.json`` (per run and aggregated over
seeds) and two figures: ``DIR/fig7_position_error.png`` (position error of every run, like the
paper's Fig. 7) and ``DIR/fig8_commands.png`` (the tilt commands, Fig. 8), plus a per-seed bar
chart of the headline metrics (``DIR/metrics.png``).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from tactile_servo.paths import resolve_config_path
from tactile_servo.run import add_driver_arguments, add_seeds_argument, run
from tactile_servo.spec.experiment import load_experiment, parse_sets
from tactile_servo.spec.scenarios import load_scenario_set
from tactile_servo.analysis.ball import reference_lateral
from tactile_servo.analysis.ball_plots import LAYOUT_PARAM
from tactile_servo.analysis.bottle import push_schedule
from tactile_servo.core.skin_layout import SkinLayout
from tactile_servo.studies.comparison import (BALL_METRICS, aggregate, ball_figures,
                                              ball_markdown, bottle_figures, bottle_markdown,
                                              metrics_figure, pad_figures, pad_markdown,
                                              scenario_figure)
from tactile_servo.studies.sweep import run_sweep
from tactile_servo.spec.arguments import COUNT, SECONDS

__all__ = ["compare", "compare_on_scenarios", "add_arguments", "main"]


def compare(experiments: list[str], seeds: list[int], out: str | Path,
            overwrite: bool = False, sets: list[str] = (), layout: str = "processes",
            driver: str = "graph", duration_s: float | None = None) -> dict:
    """``sets`` (``node.param=value``) apply to the experiments that run that node; ``driver``
    ``in-process`` runs each experiment in one process without ROS
    (tactile_servo.run.in_process); ``duration_s`` replaces the files' durations."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    exps = [load_experiment(resolve_config_path(p)) for p in experiments]
    names = [e.name for e in exps]
    if len(set(names)) != len(names):
        raise ValueError(f"experiment names must differ, got {names}")
    modules = {e.run.analysis.module for e in exps}
    if len(modules) != 1:
        raise ValueError(f"the experiments compared must share their analysis module, got "
                         f"{sorted(modules)}")
    def run_one(path, folder, seed, sets):
        return run(path, folder, driver=driver, layout=layout, seed=seed, sets=sets,
                   duration_s=duration_s, progress=True, overwrite=overwrite)
    runs: dict[str, list[dict]] = {n: [] for n in names}
    total = len(exps) * len(seeds)
    for i, (path, exp) in enumerate((p, e) for p, e in zip(experiments, exps)):
        for j, seed in enumerate(seeds):
            print(f"[{i * len(seeds) + j + 1}/{total}] {exp.name} seed {seed}", flush=True)
            mine = [s for s in sets if s.partition(".")[0] in exp.nodes]
            runs[exp.name].append(run_one(path, out / exp.name / f"seed-{seed}", seed, mine))
    if modules == {"pad"}:
        result = {"seeds": seeds, "experiments": {n: str(p) for n, p in zip(names, experiments)},
                  "sets": list(sets), "runs": runs}
        (out / "comparison.json").write_text(json.dumps(result, indent=2))
        (out / "comparison.md").write_text(pad_markdown(names, runs, seeds, sets))
        result["figures"] = pad_figures(out, names, seeds, runs)
        return result
    if modules == {"ball"}:
        folders = {n: [(f"seed {s}", out / n / f"seed-{s}") for s in seeds] for n in names}
        return _ball_result(out, names, experiments, exps, runs, folders,
                            f"Seeds {', '.join(map(str, seeds))}; mean (min .. max) over seeds.",
                            sets, {"seeds": seeds})
    summary = {n: aggregate(runs[n]) for n in names}
    result = {"seeds": seeds, "experiments": {n: str(p) for n, p in zip(names, experiments)},
              "sets": list(sets),
              "summary": summary, "runs": runs}
    (out / "comparison.json").write_text(json.dumps(result, indent=2))
    (out / "comparison.md").write_text(bottle_markdown(names, summary, seeds, sets))
    reference = {n: runs[n][0]["reference_m"] for n in names}
    pushes = {e.name: push_schedule(e, parse_sets([x for x in sets
                                                   if x.partition(".")[0] in e.nodes], e))
              for e in exps}
    bottle_figures(out, names, seeds, reference, pushes, runs)
    metrics_figure(out, names, seeds, runs)
    return result


def compare_on_scenarios(experiments: list[str], scenarios: str, count: int | None,
                         out: str | Path, sets: list[str] = (), driver: str = "in-process",
                         workers: int | None = None, scheduler: str | None = None) -> dict:
    """Every experiment on the first ``count`` scenarios of a set, each experiment a sweep
    (:mod:`tactile_servo.studies.sweep`, on Dask) into ``DIR/<experiment name>/``; then the table
    of the seed comparison over the scenarios (``comparison.md``, ``comparison.json``) and
    ``scenarios.png`` (RMS position error and command total variation per scenario)."""
    out = Path(out)
    scenario_set = load_scenario_set(resolve_config_path(scenarios))
    exps = [load_experiment(resolve_config_path(p)) for p in experiments]
    names = [e.name for e in exps]
    modules = {e.run.analysis.module for e in exps}
    if len(set(names)) != len(names) or len(modules) != 1:
        raise ValueError(f"--scenarios compares experiments of one kind (bottle or pad) and "
                         f"different names, got {names} ({sorted(modules)})")
    runs, failed, ids, rows = {}, {}, [], {}
    for path, exp in zip(experiments, exps):
        mine = [s for s in sets if s.partition(".")[0] in exp.nodes]
        result = run_sweep(path, scenario_set, out / exp.name, count=count, grid={},
                           driver=driver, workers=workers, scheduler=scheduler, sets=mine)
        rows[exp.name] = result.rows
        runs[exp.name] = [r["metrics"] for r in result.rows if r["status"] == "ok"]
        failed[exp.name] = [r["run_id"] for r in result.rows if r["status"] != "ok"]
        ids = [r["task"].scenario["index"] for r in result.rows]
    if modules == {"pad"}:
        return _pad_scenarios_result(out, scenarios, scenario_set.name, names, experiments,
                                     runs, failed, ids, sets)
    if modules == {"ball"}:
        label = (f"{len(ids)} scenarios of {scenario_set.name} ({scenarios}); mean (min .. max) "
                 f"over scenarios." + "".join(f" {n}: {len(f)} runs failed ({', '.join(f[:5])})."
                                              for n, f in failed.items() if f))
        folders = {n: [(r["run_id"], out / n / "runs" / r["run_id"]) for r in rows[n]
                       if r["status"] == "ok"] for n in names}
        result = _ball_result(out, names, experiments, exps, runs, folders, label, sets,
                              {"scenarios": scenarios, "count": len(ids),
                               "failed_runs": failed})
        scenario_figure(out, names, runs)
        result["figures"].append("scenarios.png")
        return result
    summary = {n: aggregate(runs[n]) for n in names if runs[n]}
    n_cases = len(ids)
    label = (f"{n_cases} scenarios of {scenario_set.name} ({scenarios}); mean (min .. max) over "
             f"scenarios." + "".join(f" {n}: {len(f)} runs failed ({', '.join(f[:5])})."
                                     for n, f in failed.items() if f))
    result = {"scenarios": scenarios, "count": n_cases, "experiments": dict(zip(names,
                                                                               experiments)),
              "sets": list(sets), "summary": summary, "failed_runs": failed, "runs": runs}
    out.mkdir(parents=True, exist_ok=True)
    (out / "comparison.json").write_text(json.dumps(result, indent=2))
    (out / "comparison.md").write_text(bottle_markdown([n for n in names if n in summary], summary,
                                                 [], sets, label))
    scenario_figure(out, names, runs)
    result["figures"] = ["scenarios.png"]
    return result


def _ball_result(out: Path, names: list[str], experiments: list[str], exps: list, runs: dict,
                 folders: dict, cases: str, sets, extra: dict) -> dict:
    """The ball's table and figures, over seeds or scenarios."""
    summary = {n: aggregate(runs[n], BALL_METRICS) for n in names if runs[n]}
    result = {**extra, "experiments": dict(zip(names, map(str, experiments))),
              "sets": list(sets), "summary": summary, "runs": runs}
    out.mkdir(parents=True, exist_ok=True)
    (out / "comparison.json").write_text(json.dumps(result, indent=2))
    (out / "comparison.md").write_text(ball_markdown([n for n in names if n in summary],
                                                     summary, cases, sets))
    first = exps[0]
    layout = SkinLayout.load(resolve_config_path(first.param(LAYOUT_PARAM,
                                                             "skin/forearm_layout.yaml")))
    reference = {n: runs[n][0]["reference_m"] for n in names if runs[n]}
    lateral = {e.name: reference_lateral(e) for e in exps}
    result["figures"] = ball_figures(out, {n: folders[n] for n in reference}, layout,
                                     reference, lateral)
    return result


def _pad_scenarios_result(out: Path, scenarios: str, set_name: str, names: list[str],
                          experiments: list[str], runs: dict, failed: dict, ids: list[int],
                          sets) -> dict:
    """The pad's table over scenarios: one row per experiment and scenario."""
    labels = [f"{set_name}-{i:05d}" for i in ids]
    result = {"scenarios": scenarios, "count": len(ids),
              "experiments": dict(zip(names, experiments)), "sets": list(sets),
              "failed_runs": failed, "runs": runs}
    out.mkdir(parents=True, exist_ok=True)
    (out / "comparison.json").write_text(json.dumps(result, indent=2))
    text = pad_markdown(names, runs, labels, sets, label_name="scenario")
    text += "".join(f"- {n}: {len(f)} runs failed to run ({', '.join(f[:5])})\n"
                    for n, f in failed.items() if f)
    (out / "comparison.md").write_text(text)
    result["figures"] = []
    return result


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiments", nargs="+",
                        help="experiment files (config/experiments/...)")
    add_seeds_argument(parser)
    parser.add_argument("--out", required=True,
                        help="DIR/<experiment>/seed-<k>/, tables, figures")
    parser.add_argument("--overwrite", action="store_true")
    parser.add_argument("--duration", type=SECONDS, default=None,
                        help="sim seconds of every run of --seeds (default: each file's)")
    parser.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="override a parameter in every experiment that runs NODE")
    add_driver_arguments(parser, "as for experiment (with --scenarios: in-process unless "
                                 "--graph)")
    parser.add_argument("--scenarios", default=None, metavar="SET.yaml",
                        help="instead of --seeds: the scenarios of a set "
                             "(config/scenarios/...), each experiment a sweep on Dask")
    parser.add_argument("--count", type=COUNT, default=None,
                        help="the first K scenarios of the set")
    parser.add_argument("--graph", action="store_true",
                        help="with --scenarios: the node graph per run")


def main(args: argparse.Namespace) -> int:
    seeds = args.seeds
    try:
        if args.scenarios:
            result = compare_on_scenarios(args.experiments, args.scenarios, args.count,
                                          args.out, args.set,
                                          "graph" if args.graph else "in-process")
        else:
            result = compare(args.experiments, seeds, args.out, args.overwrite, args.set,
                             args.layout, args.driver, args.duration)
    except KeyboardInterrupt:
        return 130
    print((Path(args.out) / "comparison.md").read_text())
    figures = result.get("figures", ["fig7_position_error.png", "fig8_commands.png",
                                     "metrics.png"])
    print(f"wrote {args.out}/comparison.md, comparison.json, {', '.join(figures)}")
    return 0
