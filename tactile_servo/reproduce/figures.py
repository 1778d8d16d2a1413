"""The figures of ``tactile-servo reproduce``, each in the form of the paper's figure it stands
beside, drawn from the runs' folders (series files, steps files) and the analyses' results.

:func:`draw_figures` writes every figure the claims name (:mod:`tactile_servo.reproduce.claims`)
into ``DIR/figures/`` and returns the names it wrote. No ROS, no PyBullet.
"""
from __future__ import annotations

import functools
import shutil
from pathlib import Path

import numpy as np

from tactile_servo.analysis.ball import reference_lateral
from tactile_servo.analysis.ball_plots import LAYOUT_PARAM, plot_trajectory
from tactile_servo.analysis.bottle import push_schedule, run_series
from tactile_servo.analysis.pad import ncc_threshold, read_steps
from tactile_servo.bench.calibration_map import SETTLING_MAX_S
from tactile_servo.core.skin_layout import SkinLayout
from tactile_servo.paths import resolve_config_path
from tactile_servo.reproduce.plan import EXPERIMENTS
from tactile_servo.spec.experiment import load_experiment, parse_sets
from tactile_servo.studies.comparison import bottle_panel, draw_bottle_panel
from tactile_servo.studies.objective import fell

__all__ = ["draw_figures"]

SETTLING_BAND_M = 0.005


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _finish(fig, axes, path: Path, grid: str = "both") -> None:
    for ax in np.atleast_1d(axes).flat:
        ax.grid(alpha=0.3, axis=grid)
    fig.savefig(path, dpi=100)
    _plt().close(fig)


def _folder(row: dict) -> Path:
    return Path(row["task"].out)


def _ok(rows):
    return [r for r in rows if r["status"] == "ok"]


@functools.cache
def _experiment(path: str):
    return load_experiment(path)


def _panel(title: str, rows: list[dict], reference_m: float):
    """The runs of ``rows`` (the ok ones) as one panel: their series by label, and the panel
    (span, the pushes that acted, the falls) from their metrics and push schedules."""
    done = _ok(rows)
    series = {r["task"].point["label"]: run_series(_folder(r)) for r in done}
    runs = {r["task"].point["label"]: r["metrics"] for r in done}
    pushes = set()
    for r in done:
        exp = _experiment(r["task"].experiment)
        pushes.update(push_schedule(exp, parse_sets(list(r["task"].sets), exp)))
    return bottle_panel(title, series, reference_m, sorted(pushes), runs), series


def _bottle_runs(path: Path, rows: dict, reference_m: float) -> None:
    """Figs. 7 and 8: the PID's and the DDMPC's undisturbed runs, position error and tilt
    command, on the same axes."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(12, 6), sharex=True, sharey="row",
                             constrained_layout=True)
    for col, (key, title) in enumerate((("pid", "PID (Fig. 7), no push"),
                                        ("ddmpc", "DDMPC (Fig. 8), no push"))):
        panel, series = _panel(title, rows[f"{key}_undisturbed"], reference_m)
        draw_bottle_panel(axes[0, col], panel, series, "position")
        draw_bottle_panel(axes[1, col], panel, series, "command")
        axes[1, col].set_xlabel("sim time [s]")
    _finish(fig, axes, path)


def _pushes(path: Path, rows: dict, reference_m: float) -> None:
    """Fig. 9: a run with the file's pushes per controller, the 5 mm band and each push's
    settling."""
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(12, 6), sharex=True, sharey=True,
                             constrained_layout=True)
    for ax, key in zip(axes, ("pid", "ddmpc")):
        first = _ok(rows[f"{key}_pushes"])[:1]
        panel, series = _panel(key.upper(), first, reference_m)
        draw_bottle_panel(ax, panel, series, "position")
        for r in first:
            m = r["metrics"]
            for t, settle in zip(m.get("disturbance_times_s", []), m.get("settling_time_s", [])):
                if settle is not None and panel.span_s[0] <= t <= panel.span_s[1]:
                    ax.axvspan(t, t + settle, color="C2" if settle <= SETTLING_MAX_S else "C1",
                               alpha=0.15)
        ax.set_title(f"{ax.get_title()}; shaded: until settled in the "
                     f"{1e3 * SETTLING_BAND_M:g} mm band (green: within {SETTLING_MAX_S:g} s)",
                     fontsize=9)
        ax.axhspan(-1e3 * SETTLING_BAND_M, 1e3 * SETTLING_BAND_M, color="0.85", zorder=0)
    axes[-1].set_xlabel("sim time [s]")
    _finish(fig, axes, path)


def _eval_scenarios(path: Path, rows: dict) -> None:
    """Every evaluation scenario's RMS position error per controller; x: the bottle fell."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(12, 4), constrained_layout=True)
    cases = (("pid_eval_no_pushes", "PID, pushes removed"), ("pid_eval", "PID"),
             ("ddmpc_eval", "DDMPC"))
    width = 0.8 / len(cases)
    for k, (group, label) in enumerate(cases):
        rs = rows[group]
        x = np.arange(len(rs)) + (k - 1) * width
        rms = [1e3 * r["metrics"]["rms_position_error_m"] if r["status"] == "ok" else 0.0
               for r in rs]
        ax.bar(x, rms, width, label=label, color=f"C{k}")
        lost = [i for i, r in enumerate(rs) if r["status"] != "ok" or fell(r["metrics"])]
        ax.plot(x[lost], [1.0] * len(lost), "kx", ms=8)
    ax.set_xticks(np.arange(len(rows["pid_eval"])),
                  [r["task"].point["label"].rsplit("-", 1)[-1] for r in rows["pid_eval"]],
                  fontsize=7, rotation=90)
    ax.set_xlabel("evaluation scenario (x: the bottle fell or the run failed)")
    ax.set_ylabel("RMS position error [mm]")
    ax.legend(fontsize=8)
    _finish(fig, ax, path, "y")


def _ladder(path: Path, rows: dict, sizes: list[float]) -> None:
    """The push ladder: per size, the seeds on which each controller kept the bottle."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.6), constrained_layout=True)
    x = np.arange(len(sizes))
    for k, key in enumerate(("pid", "ddmpc")):
        kept, runs = [], []
        for size in sizes:
            rung = [r for r in rows[f"{key}_ladder"]
                    if r["task"].point["label"].startswith(f"push-{size:g}-")]
            kept.append(sum(r["status"] == "ok" and not fell(r["metrics"]) for r in rung))
            runs.append(len(rung))
        ax.bar(x + (k - 0.5) * 0.38, kept, 0.38, label=key.upper(), color=f"C{k}")
    ax.plot(x, runs, "k_", ms=20, label="seeds")
    ax.set_xticks(x, [f"{s:g}" for s in sizes])
    ax.set_xlabel("single push [N s]")
    ax.set_ylabel("seeds that kept the bottle")
    ax.legend(fontsize=8)
    _finish(fig, ax, path, "y")


def _mass(path: Path, rows: dict, reference_m: float) -> None:
    """The DDMPC with the data of the 0.5 kg bottle balancing other bottles."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(12, 3.6), constrained_layout=True)
    panel, series = _panel("DDMPC, data of the 0.5 kg bottle: other bottles, with pushes",
                           rows["ddmpc_mass"], reference_m)
    draw_bottle_panel(ax, panel, series, "position")
    ax.set_xlabel("sim time [s]")
    _finish(fig, ax, path)


def _pad_steps(path: Path, rows: dict) -> None:
    """Figs. 7 and 9: NCC and desired step over time, objects 1 and 2, every seed; a cross
    where the servo stopped the pad."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(12, 6), sharex=True, constrained_layout=True)
    for col, k in enumerate(("1", "2")):
        done = _ok(rows[f"jacobian_object{k}"])
        for r in done:
            table = read_steps(_folder(r))
            if table is None:
                continue
            label = r["task"].point["label"]
            axes[0, col].plot(table.t, table.ncc, lw=0.6, label=label)
            line, = axes[1, col].plot(table.t, table.step, lw=0.9, label=label)
            if table.halt is not None:
                axes[1, col].plot([table.t[table.halt]], [table.step[table.halt]], "x",
                                  color=line.get_color(), ms=8, mew=2)
        if done:
            exp = _experiment(done[0]["task"].experiment)
            axes[1, col].axvline(done[0]["metrics"]["teach_duration_s"], color="0.4", ls=":",
                                 label="teach duration")
            axes[1, col].axhline(done[0]["metrics"]["steps_total"], color="0.4", lw=0.8)
            threshold = ncc_threshold(exp, parse_sets(list(done[0]["task"].sets), exp))
            axes[0, col].axhline(threshold, color="C3", ls="--", lw=0.8,
                                 label=f"step switch at {threshold:g}")
            axes[0, col].legend(fontsize=7, loc="lower right")
        completed = sum(bool(r["metrics"].get("completed")) for r in done)
        axes[0, col].set_title(f"object {k} (Fig. {7 if k == '1' else 9}a): NCC")
        axes[1, col].set_title(f"object {k} (Fig. {7 if k == '1' else 9}b): desired step; "
                               f"{completed} / {len(done)} completed (x: stopped)", fontsize=10)
        axes[1, col].set_xlabel("sim time [s]")
        axes[1, col].legend(fontsize=7, loc="lower right")
    axes[0, 0].set_ylabel("R_NCC")
    axes[1, 0].set_ylabel("step")
    _finish(fig, axes, path)


def _range_contrast(path: Path, rows: dict) -> None:
    """Fig. 2: how far along the taught path each run tracked, dynamic against fixed."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 4), constrained_layout=True)
    labels, y = [], 0
    for k in ("1", "2"):
        for group, color in ((f"jacobian_object{k}", "C2"), (f"fixed_object{k}", "C3")):
            for r in _ok(rows[group]):
                ax.barh(y, 1e3 * r["metrics"]["tracked_y_m"], 0.6, color=color)
                labels.append(f"{'dynamic' if group.startswith('jac') else 'fixed'} "
                              f"obj {k} {r['task'].point['label']}")
                y += 1
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    ax.set_xlabel("tracked along the taught path, y [mm]")
    ax.set_title("range of motion (Fig. 2): the dynamic Jacobian (green) against the start "
                 "region's held fixed (red)")
    _finish(fig, ax, path, "x")


def _pad_eval(path: Path, rows: dict) -> None:
    """The evaluation scenarios of each object: the share of steps matched per run."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 3.6), constrained_layout=True)
    for k in ("1", "2", "3"):
        rs = rows[f"jacobian_object{k}_eval"]
        share = [r["metrics"]["steps_matched"] / r["metrics"]["steps_total"]
                 if r["status"] == "ok" else 0.0 for r in rs]
        x = np.arange(len(rs)) + (int(k) - 2) * 0.27
        ax.bar(x, share, 0.27, label=f"object {k}", color=f"C{int(k) - 1}")
    ax.set_xlabel("evaluation scenario")
    ax.set_ylabel("share of the steps matched")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8)
    _finish(fig, ax, path, "y")


def _ball(path: Path, rows: dict) -> None:
    """The ball in 2-D: the contact point's path, the DDMPC's runs (the PID's in their own
    file beside)."""
    exp = load_experiment(resolve_config_path(EXPERIMENTS["ball_ddmpc"]))
    layout = SkinLayout.load(resolve_config_path(exp.param(LAYOUT_PARAM,
                                                           "skin/forearm_layout.yaml")))
    for key, file in (("ball_ddmpc", path), ("ball_pid", path.with_name("ball_pid.png"))):
        done = _ok(rows[f"{key}_eval"])
        series = [(r["task"].point["label"], run_series(_folder(r))) for r in done]
        ref = done[0]["metrics"]["reference_m"] if done else 0.0
        plot_trajectory(series, layout, ref, reference_lateral(exp), file)


def draw_figures(out: Path, rows: dict[str, list[dict]], analyses: dict,
                 ladder_n_s: list[float], papers: tuple[str, ...]) -> list[str]:
    """Every figure of the claims of ``papers`` into ``out/figures/``; the names written."""
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    copies = []
    if "000" in papers:
        reference = next((r["metrics"]["reference_m"] for r in _ok(rows["pid_undisturbed"])),
                         0.13)
        _bottle_runs(figs / "fig7_fig8_runs.png", rows, reference)
        _pushes(figs / "fig9_pushes.png", rows, reference)
        _eval_scenarios(figs / "eval_scenarios.png", rows)
        _ladder(figs / "push_ladder.png", rows, ladder_n_s)
        _mass(figs / "mass.png", rows, reference)
        copies += [(name, out / "analyses" / name)
                   for name in ("fig4_velocity.png", "predictor.png")]
    if "001" in papers:
        _pad_steps(figs / "pad_steps.png", rows)
        first = next((r for r in _ok(rows["jacobian_object1"])
                      if (_folder(r) / "images.png").is_file()), None)
        if first is not None:  # Figs. 8 and 10: desired against observed (the run's own plot)
            copies.append(("pad_images.png", _folder(first) / "images.png"))
        _range_contrast(figs / "fig2_range.png", rows)
    if "beyond" in papers:
        _pad_eval(figs / "pad_eval.png", rows)
        _ball(figs / "ball_ddmpc.png", rows)
        copies.append(("phase.png", out / "map" / "phase.png"))
    for name, source in copies:
        if source.is_file():
            shutil.copyfile(source, figs / name)
    return sorted(p.name for p in figs.glob("*.png"))
