"""``tactile-servo compare A.yaml B.yaml --seeds 1,2,3,4,5 --out DIR``: the papers' comparisons.

Bottle experiments (paper 000, section IV; below); pad experiments (paper 001: the experiments'
``analysis.module`` is ``pad``) get a table with one row per run (steps matched, failed step, time
to complete, NCC at the switches, path error, contact force; ``DIR/comparison.md``) and the
desired step over time of every run (``DIR/steps.png``). The experiments compared must share
their analysis module.

Runs every experiment on every seed (same noise, same pushes: the seed and the experiment files'
scenario are the same), keeps each run in ``DIR/<experiment name>/seed-<k>/`` (metrics.json, bag,
plots), then writes ``DIR/comparison.md`` and ``DIR/comparison.json`` (per run and aggregated over
seeds) and two figures: ``DIR/fig7_position_error.png`` (position error of every run, like the
paper's Fig. 7) and ``DIR/fig8_commands.png`` (the tilt commands, Fig. 8), plus a per-seed bar
chart of the headline metrics (``DIR/metrics.png``).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from tactile_servo.experiment import run_experiment
from tactile_servo.experiment_file import load_experiment
from tactile_servo.paths import resolve_config_path

__all__ = ["compare", "main"]

METRICS = ("bottle_fell", "time_on_skin_s", "rms_position_error_m", "max_abs_position_error_m",
           "oscillation_rms_m", "steady_error_m", "command_total_variation_rad",
           "command_total_variation_common_rate_rad", "realtime_factor")


def _aggregate(runs: list[dict]) -> dict:
    out = {"runs": len(runs), "falls": int(sum(bool(r["bottle_fell"]) for r in runs))}
    for key in METRICS[1:]:
        # older metrics files lack the newer keys; a run without quiet samples has NaN
        v = np.array([r.get(key, math.nan) for r in runs], dtype=float)
        v = v[np.isfinite(v)]
        out[key] = ({"mean": float(v.mean()), "min": float(v.min()), "max": float(v.max())}
                    if len(v) else {"mean": math.nan, "min": math.nan, "max": math.nan})
    over = [o for r in runs for o in r.get("overshoot_m", []) if o is not None]
    out["overshoot_m"] = {"mean": float(np.mean(over)) if over else math.nan,
                          "max": float(np.max(over)) if over else math.nan,
                          "pushes": len(over)}
    settle = [s for r in runs for s in r.get("settling_time_s", []) if s is not None]
    out["settling_time_s"] = {"mean": float(np.mean(settle)) if settle else math.nan,
                              "max": float(np.max(settle)) if settle else math.nan,
                              "settled": len(settle),
                              "pushes": sum(len(r.get("settling_time_s", [])) for r in runs)}
    return out


def _markdown(names: list[str], summary: dict, seeds: list[int], sets=(),
              cases: str | None = None) -> str:
    cases = cases or f"Seeds {', '.join(map(str, seeds))}; mean (min .. max) over seeds."
    lines = [cases
             + (f" Overrides: {', '.join(sets)}." if sets else ""), "",
             "| metric | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    lines.append("| falls | " + " | ".join(f"{summary[n]['falls']} / {summary[n]['runs']}"
                                           for n in names) + " |")
    units = {"rms_position_error_m": ("RMS position error [mm]", 1e3),
             "max_abs_position_error_m": ("max position error [mm]", 1e3),
             "oscillation_rms_m": ("oscillation (RMS in quiet windows) [mm]", 1e3),
             "steady_error_m": ("steady error (mean in quiet windows) [mm]", 1e3),
             "command_total_variation_rad": ("command total variation [rad]", 1.0),
             "command_total_variation_common_rate_rad": ("command TV at 50 Hz [rad]", 1.0),
             "time_on_skin_s": ("time on the skin [s]", 1.0),
             "realtime_factor": ("real-time factor", 1.0)}
    for key, (label, k) in units.items():
        cells = [f"{k * summary[n][key]['mean']:.3g} ({k * summary[n][key]['min']:.3g} .. "
                 f"{k * summary[n][key]['max']:.3g})" for n in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    cells = []
    for n in names:
        st = summary[n]["settling_time_s"]
        cells.append(f"{st['mean']:.3g} s (max {st['max']:.3g}; {st['settled']}/{st['pushes']} "
                     f"settled)" if st["settled"] else f"none of {st['pushes']} settled")
    lines.append("| settling after a push | " + " | ".join(cells) + " |")
    cells = [f"{1e3 * summary[n]['overshoot_m']['mean']:.3g} mm (max "
             f"{1e3 * summary[n]['overshoot_m']['max']:.3g})" if summary[n]["overshoot_m"]["pushes"]
             else "-" for n in names]
    lines.append("| overshoot after a push | " + " | ".join(cells) + " |")
    if len(names) == 2:
        a, b = names
        tv = summary[b]["command_total_variation_rad"]["mean"] / \
            summary[a]["command_total_variation_rad"]["mean"]
        rms = summary[b]["rms_position_error_m"]["mean"] / summary[a]["rms_position_error_m"]["mean"]
        lines += ["", f"{b} / {a}: total variation x{tv:.2f}, RMS position error x{rms:.2f}."]
    return "\n".join(lines) + "\n"


def _figures(out: Path, names: list[str], seeds: list[int], reference: dict[str, float]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tactile_servo.analysis.bottle import series_from_bag

    series = {(n, s): series_from_bag(out / n / f"seed-{s}" / "bag") for n in names for s in seeds}
    for fname, what, ylabel in (("fig7_position_error.png", "position", "position error [mm]"),
                                ("fig8_commands.png", "command", "alpha command [deg]")):
        fig, axes = plt.subplots(len(names), 1, figsize=(11, 3.2 * len(names)), sharex=True,
                                 sharey=True, constrained_layout=True)
        for ax, n in zip(np.atleast_1d(axes), names):
            for s in seeds:
                d = series[(n, s)]
                if what == "position":
                    ax.plot(d.t_truth, 1e3 * (d.c_true - reference[n]), lw=0.8,
                            label=f"seed {s}")
                else:
                    ax.plot(d.t_tilt, np.degrees(d.alpha), lw=0.8, label=f"seed {s}")
            ax.set_title(n)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8, ncol=len(seeds))
        np.atleast_1d(axes)[-1].set_xlabel("sim time [s]")
        fig.savefig(out / fname, dpi=100)
        plt.close(fig)


def _metrics_figure(out: Path, names: list[str], seeds: list[int], runs: dict):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = (("rms_position_error_m", 1e3, "RMS position error [mm]"),
            ("max_abs_position_error_m", 1e3, "max position error [mm]"),
            ("command_total_variation_rad", 1.0, "command total variation [rad]"))
    fig, axes = plt.subplots(1, len(keys), figsize=(13, 3.8), constrained_layout=True)
    width = 0.8 / len(names)
    x = np.arange(len(seeds))
    for ax, (key, k, label) in zip(axes, keys):
        for i, n in enumerate(names):
            ax.bar(x + i * width, [k * r[key] for r in runs[n]], width, label=n)
        ax.set_xticks(x + width * (len(names) - 1) / 2, [f"seed {s}" for s in seeds])
        ax.set_title(label)
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8)
    fig.savefig(out / "metrics.png", dpi=100)
    plt.close(fig)


def compare(experiments: list[str], seeds: list[int], out: str | Path,
            overwrite: bool = False, sets: list[str] = (), layout: str = "processes",
            driver: str = "graph") -> dict:
    """``sets`` (``node.param=value``) apply to the experiments that run that node; ``driver``
    ``in-process`` runs each experiment in one process without ROS (sim_bridge.in_process)."""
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
    if driver == "in-process":
        from sim_bridge.in_process import run_in_process

        def run_one(path, folder, seed, sets):
            return run_in_process(path, folder, seed=seed, sets=sets, overwrite=overwrite)
    else:
        def run_one(path, folder, seed, sets):
            return run_experiment(path, folder, seed=seed, overwrite=overwrite, sets=sets,
                                  layout=layout)
    runs: dict[str, list[dict]] = {n: [] for n in names}
    total = len(exps) * len(seeds)
    for i, (path, exp) in enumerate((p, e) for p, e in zip(experiments, exps)):
        for j, seed in enumerate(seeds):
            print(f"[{i * len(seeds) + j + 1}/{total}] {exp.name} seed {seed}", flush=True)
            mine = [s for s in sets if s.partition(".")[0] in exp.nodes]
            runs[exp.name].append(run_one(path, out / exp.name / f"seed-{seed}", seed, mine))
    if modules == {"pad"}:
        from tactile_servo.analysis import pad

        result = {"seeds": seeds, "experiments": {n: str(p) for n, p in zip(names, experiments)},
                  "sets": list(sets), "runs": runs}
        (out / "comparison.json").write_text(json.dumps(result, indent=2))
        (out / "comparison.md").write_text(pad.comparison_markdown(names, runs, seeds, sets))
        result["figures"] = pad.comparison_figures(out, names, seeds, runs)
        return result
    summary = {n: _aggregate(runs[n]) for n in names}
    result = {"seeds": seeds, "experiments": {n: str(p) for n, p in zip(names, experiments)},
              "sets": list(sets),
              "summary": summary, "runs": runs}
    (out / "comparison.json").write_text(json.dumps(result, indent=2))
    (out / "comparison.md").write_text(_markdown(names, summary, seeds, sets))
    reference = {n: runs[n][0]["reference_m"] for n in names}
    _figures(out, names, seeds, reference)
    _metrics_figure(out, names, seeds, runs)
    return result


def compare_on_scenarios(experiments: list[str], scenarios: str, count: int | None,
                         out: str | Path, sets: list[str] = (), driver: str = "in-process",
                         workers: int | None = None, scheduler: str | None = None) -> dict:
    """Every experiment on the first ``count`` scenarios of a set, each experiment a sweep
    (:mod:`tactile_servo.sweep`, on Dask) into ``DIR/<experiment name>/``; then the table of
    the seed comparison over the scenarios (``comparison.md``, ``comparison.json``) and
    ``scenarios.png`` (RMS position error and command total variation per scenario)."""
    from tactile_servo.scenarios import load_scenario_set
    from tactile_servo.sweep import parse_grid, run_sweep

    out = Path(out)
    scenario_set = load_scenario_set(resolve_config_path(scenarios))
    exps = [load_experiment(resolve_config_path(p)) for p in experiments]
    names = [e.name for e in exps]
    if len(set(names)) != len(names) or {e.run.analysis.module for e in exps} != {"bottle"}:
        raise ValueError(f"--scenarios compares bottle experiments of different names, got "
                         f"{names}")
    runs, failed, ids = {}, {}, []
    for path, exp in zip(experiments, exps):
        mine = [s for s in sets if s.partition(".")[0] in exp.nodes]
        grid = parse_grid([f"{k}={v}" for k, _, v in (s.partition("=") for s in mine)])
        result = run_sweep(path, scenario_set, out / exp.name, count=count, grid=grid,
                           driver=driver, workers=workers, scheduler=scheduler)
        runs[exp.name] = [r["metrics"] for r in result.rows if r["status"] == "ok"]
        failed[exp.name] = [r["run_id"] for r in result.rows if r["status"] != "ok"]
        ids = [r["task"].scenario["index"] for r in result.rows]
    summary = {n: _aggregate(runs[n]) for n in names if runs[n]}
    n_cases = len(ids)
    label = (f"{n_cases} scenarios of {scenario_set.name} ({scenarios}); mean (min .. max) over "
             f"scenarios." + "".join(f" {n}: {len(f)} runs failed ({', '.join(f[:5])})."
                                     for n, f in failed.items() if f))
    result = {"scenarios": scenarios, "count": n_cases, "experiments": dict(zip(names,
                                                                               experiments)),
              "sets": list(sets), "summary": summary, "failed_runs": failed, "runs": runs}
    out.mkdir(parents=True, exist_ok=True)
    (out / "comparison.json").write_text(json.dumps(result, indent=2))
    (out / "comparison.md").write_text(_markdown([n for n in names if n in summary], summary,
                                                 [], sets, label))
    _scenario_figure(out, names, runs)
    result["figures"] = ["scenarios.png"]
    return result


def _scenario_figure(out: Path, names: list[str], runs: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    for n in names:
        ok = [r for r in runs[n] if not r["bottle_fell"]]
        axes[0].scatter([1e3 * r["rms_position_error_m"] for r in ok],
                        [r["command_total_variation_rad"] for r in ok], s=14,
                        label=f"{n} ({len(runs[n]) - len(ok)} falls)")
    axes[0].set_xlabel("RMS position error [mm]")
    axes[0].set_ylabel("command total variation [rad]")
    axes[0].set_title("each scenario (falls left out)")
    axes[0].legend(fontsize=8)
    axes[1].boxplot([[1e3 * r["rms_position_error_m"] for r in runs[n] if not r["bottle_fell"]]
                     or [np.nan] for n in names], tick_labels=names)
    axes[1].set_ylabel("RMS position error [mm]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.savefig(out / "scenarios.png", dpi=100)
    plt.close(fig)


def main(args) -> int:
    seeds = args.seeds
    try:
        if args.scenarios:
            result = compare_on_scenarios(args.experiments, args.scenarios, args.count,
                                          args.out, args.set,
                                          "graph" if args.graph else "in-process")
        else:
            result = compare(args.experiments, seeds, args.out, args.overwrite, args.set,
                             args.layout, args.driver)
    except KeyboardInterrupt:
        return 130
    print((Path(args.out) / "comparison.md").read_text())
    figures = result.get("figures", ["fig7_position_error.png", "fig8_commands.png",
                                     "metrics.png"])
    print(f"wrote {args.out}/comparison.md, comparison.json, {', '.join(figures)}")
    return 0
