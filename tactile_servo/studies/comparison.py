"""The tables and figures of a comparison, for each paper (no ROS at import: the bottle's figures
read the runs' bags)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactile_servo.analysis.ball_plots import plot_trajectory
from tactile_servo.analysis.bottle import acted_pushes, run_series
from tactile_servo.analysis.pad import read_steps
from tactile_servo.studies.objective import fell

__all__ = ["METRICS", "BALL_METRICS", "aggregate", "bottle_markdown", "BottlePanel",
           "bottle_panel", "draw_bottle_panel", "bottle_figures",
           "metrics_figure", "scenario_figure", "ball_markdown", "ball_figures", "pad_markdown",
           "pad_figures"]

METRICS = ("bottle_fell", "time_on_skin_s", "rms_position_error_m", "max_abs_position_error_m",
           "oscillation_rms_m", "steady_error_m", "command_total_variation_rad",
           "command_total_variation_common_rate_rad", "realtime_factor")
# the ball's (tactile_servo.core.ball.metrics): the error is the distance in the skin plane
BALL_METRICS = ("fell", "time_on_skin_s", "rms_position_error_m", "max_abs_position_error_m",
                "rms_along_m", "rms_across_m", "command_total_variation_rad",
                "pitch_total_variation_rad", "roll_total_variation_rad",
                "command_total_variation_common_rate_rad", "realtime_factor")


def aggregate(runs: list[dict], keys: tuple[str, ...] = METRICS) -> dict:
    """A balancing experiment's runs summed up: falls, and per metric (``keys`` after the
    first, the fall flag) mean, min and max."""
    out = {"runs": len(runs), "falls": int(sum(fell(r) for r in runs))}
    for key in keys[1:]:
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


def _metric_rows(names: list[str], summary: dict, units: dict[str, tuple[str, float]],
                 settling_label: str) -> list[str]:
    """Table rows: each metric's mean (min .. max) in its unit, then the settling after pushes."""
    lines = []
    for key, (label, k) in units.items():
        cells = [f"{k * summary[n][key]['mean']:.3g} ({k * summary[n][key]['min']:.3g} .. "
                 f"{k * summary[n][key]['max']:.3g})" for n in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    cells = []
    for n in names:
        st = summary[n]["settling_time_s"]
        cells.append(f"{st['mean']:.3g} s (max {st['max']:.3g}; {st['settled']}/{st['pushes']} "
                     f"settled)" if st["settled"] else f"none of {st['pushes']} settled")
    lines.append(f"| {settling_label} | " + " | ".join(cells) + " |")
    return lines


def bottle_markdown(names: list[str], summary: dict, seeds: list[int], sets=(),
                    cases: str | None = None) -> str:
    """The table of a bottle comparison (paper 000, section IV)."""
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
    lines += _metric_rows(names, summary, units, "settling after a push")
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


@dataclass(frozen=True)
class BottlePanel:
    """One experiment's panel of Figs. 7 and 8 as drawn: the span of its runs, its set point,
    the pushes that acted in any of its runs (time [s], impulse [N s], + towards the wrist),
    where each fallen run fell (its label, time [s]) and the title's counts."""

    name: str
    span_s: tuple[float, float]
    reference_m: float
    pushes: list[tuple[float, float]]
    falls: list[tuple[str, float]]
    kept: int
    runs: int
    rms_mean_m: float


def bottle_panel(name: str, series: dict, reference_m: float,
                 pushes: list[tuple[float, float]], runs: dict[str, dict]) -> BottlePanel:
    """:class:`BottlePanel` of one experiment: ``series`` label -> its BottleSeries, ``runs``
    label -> its metrics, ``pushes`` its schedule (time, impulse)."""
    spans = {k: (d.start_s, d.end_s) for k, d in series.items()}
    falls = [(k, spans[k][0] + float(runs[k]["time_on_skin_s"])) for k in series
             if runs[k].get("bottle_fell")]
    fell_at = dict(falls)
    acted = sorted({p for k in series for p in acted_pushes(pushes, spans[k], fell_at.get(k))})
    rms = [runs[k]["rms_position_error_m"] for k in series]
    span = ((min(a for a, _ in spans.values()), max(b for _, b in spans.values())) if spans
            else (0.0, 0.0))
    return BottlePanel(name, span, reference_m, acted, falls, len(series) - len(falls),
                       len(series), float(np.mean(rms)) if rms else math.nan)


POSITION_LABEL = "e_c = c - c_ref [mm]\n(> 0: towards the wrist)"
STYLES = ["-", "--", "-.", ":"]


def draw_bottle_panel(ax, panel: BottlePanel, series: dict, what: str) -> None:
    """One panel: every run's position error (``what`` = "position") or tilt command
    ("command") over the runs' span, a cross where a run fell, the pushes that acted (dashed,
    with their impulses), the set point; the title says how many kept the bottle."""
    fell_at = dict(panel.falls)
    marked = False
    for k, (label, d) in enumerate(series.items()):
        x, y = ((d.t_truth, 1e3 * (d.c_true - panel.reference_m)) if what == "position"
                else (d.t_tilt, 1e3 * d.alpha))
        line, = ax.plot(x, y, lw=0.8, ls=STYLES[k % len(STYLES)], label=str(label))
        if label in fell_at and len(x):
            i = min(int(np.searchsorted(x, fell_at[label])), len(x) - 1)
            ax.plot([x[i]], [y[i]], "x", color=line.get_color(), ms=9, mew=2,
                    label="_" if marked else "fell")
            marked = True
    if what == "position":
        ax.axhline(0.0, color="C2", lw=0.8, label=f"c_ref = {1e3 * panel.reference_m:g} mm")
    for k, (t, impulse) in enumerate(panel.pushes):
        ax.axvline(t, color="0.6", ls="--", lw=0.8, label="_" if k else "push")
        ax.annotate(f"push {impulse:+g} N s", (t, 0.02), xycoords=("data", "axes fraction"),
                    fontsize=7, color="0.35", rotation=90)
    if panel.span_s[1] > panel.span_s[0]:
        ax.set_xlim(*panel.span_s)
    ax.set_title(f"{panel.name}: kept {panel.kept} / {panel.runs}, mean RMS e_c "
                 f"{1e3 * panel.rms_mean_m:.1f} mm", fontsize=9)
    ax.set_ylabel(POSITION_LABEL if what == "position" else "alpha command [mrad]")
    ax.grid(alpha=0.3)
    if series:
        ax.legend(loc="upper right", fontsize=7, ncol=min(len(series) + 2, 6))


def bottle_figures(out: Path, names: list[str], seeds: list[int], reference: dict[str, float],
                   pushes: dict[str, list[tuple[float, float]]], runs: dict[str, list[dict]]
                   ) -> list[BottlePanel]:
    """``fig7_position_error.png`` and ``fig8_commands.png``: every run's position error and
    tilt command, like the paper's Figs. 7 and 8 (from the runs' bags, or an in-process run's
    series file), drawn by :func:`draw_bottle_panel`. Returns the panels drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = {n: {f"seed {s}": run_series(out / n / f"seed-{s}") for s in seeds} for n in names}
    panels = [bottle_panel(n, series[n], reference[n], pushes.get(n, []),
                           dict(zip(series[n], runs[n]))) for n in names]
    for fname, what in (("fig7_position_error.png", "position"),
                        ("fig8_commands.png", "command")):
        fig, axes = plt.subplots(len(names), 1, figsize=(11, 3.2 * len(names)), sharex=True,
                                 sharey=True, constrained_layout=True)
        for ax, n, panel in zip(np.atleast_1d(axes), names, panels):
            draw_bottle_panel(ax, panel, series[n], what)
        np.atleast_1d(axes)[-1].set_xlabel("sim time [s]")
        fig.savefig(out / fname, dpi=100)
        plt.close(fig)
    return panels


def metrics_figure(out: Path, names: list[str], seeds: list[int], runs: dict) -> None:
    """``metrics.png``: the headline metrics per seed."""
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


def scenario_figure(out: Path, names: list[str], runs: dict) -> None:
    """``scenarios.png``: RMS position error and command total variation per scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    for n in names:
        ok = [r for r in runs[n] if not fell(r)]
        axes[0].scatter([1e3 * r["rms_position_error_m"] for r in ok],
                        [r["command_total_variation_rad"] for r in ok], s=14,
                        label=f"{n} ({len(runs[n]) - len(ok)} falls)")
    axes[0].set_xlabel("RMS position error [mm]")
    axes[0].set_ylabel("command total variation [rad]")
    axes[0].set_title("each scenario (falls left out)")
    axes[0].legend(fontsize=8)
    axes[1].boxplot([[1e3 * r["rms_position_error_m"] for r in runs[n] if not fell(r)]
                     or [np.nan] for n in names], tick_labels=names)
    axes[1].set_ylabel("RMS position error [mm]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.savefig(out / "scenarios.png", dpi=100)
    plt.close(fig)


def ball_markdown(names: list[str], summary: dict, cases: str, sets=()) -> str:
    """The table of a ball comparison: falls, the distance from the set point, both commands'
    total variation, settling after the pushes."""
    lines = [cases + (f" Overrides: {', '.join(sets)}." if sets else ""), "",
             "| metric | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    lines.append("| kept 20 s (no fall) | " + " | ".join(
        f"{summary[n]['runs'] - summary[n]['falls']} / {summary[n]['runs']} "
        f"({100.0 * (summary[n]['runs'] - summary[n]['falls']) / max(summary[n]['runs'], 1):.0f} %)"
        for n in names) + " |")
    units = {"time_on_skin_s": ("time on the skin [s]", 1.0),
             "rms_position_error_m": ("RMS distance from the set point [mm]", 1e3),
             "max_abs_position_error_m": ("max distance [mm]", 1e3),
             "rms_along_m": ("RMS error along [mm]", 1e3),
             "rms_across_m": ("RMS error across [mm]", 1e3),
             "command_total_variation_rad": ("command total variation, pitch + roll [rad]", 1.0),
             "pitch_total_variation_rad": ("pitch total variation [rad]", 1.0),
             "roll_total_variation_rad": ("roll total variation [rad]", 1.0),
             "command_total_variation_common_rate_rad": ("command TV at 50 Hz [rad]", 1.0),
             "realtime_factor": ("real-time factor", 1.0)}
    lines += _metric_rows(names, summary, units, "settling after a push (distance)")
    return "\n".join(lines) + "\n"


def ball_figures(out: Path, runs: dict[str, list[tuple[str, Path]]], layout, reference: dict,
                 reference_lateral: dict) -> list[str]:
    """``trajectory_<experiment>.png`` per experiment: the contact point's path of its runs on
    the skin's outline (from each run folder's bag or series file)."""
    names = []
    for n, folders in runs.items():
        series = [(label, run_series(folder)) for label, folder in folders]
        name = f"trajectory_{n}.png"
        plot_trajectory(series, layout, reference[n], reference_lateral[n], out / name)
        names.append(name)
    return names


COMPARE_KEYS = ("steps_matched", "steps_total", "tracked_y_m", "failed_step",
                "time_to_complete_s", "teach_duration_s", "ncc_at_switch", "path_error_m",
                "max_contact_force_n")


def _pad_cell(key: str, value) -> str:
    if value is None:
        return "-"
    if key == "ncc_at_switch":
        return f"{value['min']:.3f} / {value['median']:.3f}"
    if key == "path_error_m":
        return f"{1e3 * value['max']:.2f} / {1e3 * value['rms']:.2f}"
    if key == "tracked_y_m":
        return f"{1e3 * value:.1f}"
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def pad_markdown(names: list[str], runs: dict[str, list[dict]], seeds: list,
                 sets=(), label_name: str = "seed") -> str:
    """One row per experiment and seed (or scenario) with the issue's keys, then completions
    and the largest path error at a match per experiment."""
    header = ["experiment", label_name, "steps matched", "tracked along y [mm]", "failed step",
              "time to complete [s]",
              "teach [s]", "NCC at switch min / median", "path error max / RMS [mm]",
              "max contact force [N]"]
    first = (f"Seeds {', '.join(map(str, seeds))}." if label_name == "seed" else
             f"{len(seeds)} scenarios: {seeds[0]} .. {seeds[-1]}." if seeds else "No runs.")
    lines = [first + (f" Overrides: {', '.join(sets)}." if sets else ""), "",
             "| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for n in names:
        for seed, r in zip(seeds, runs[n]):
            matched = f"{r['steps_matched']} / {r['steps_total']}"
            cells = [n, str(seed), matched] + [_pad_cell(k, r.get(k)) for k in COMPARE_KEYS[2:]]
            lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    for n in names:
        done = [r for r in runs[n] if r["completed"]]
        ratio = [r["time_to_complete_s"] / r["teach_duration_s"] for r in done]
        errors = [r["path_error_m"]["max"] for r in runs[n] if r.get("path_error_m")]
        lines.append(f"- {n}: {len(done)} of {len(runs[n])} runs matched every step"
                     + (f"; time to complete / teach duration {min(ratio):.2f} .. "
                        f"{max(ratio):.2f}" if ratio else "")
                     + (f"; path error at a match at most {1e3 * max(errors):.2f} mm"
                        if errors else ""))
    return "\n".join(lines) + "\n"


def pad_figures(out: Path, names: list[str], seeds: list, runs: dict) -> list[str]:
    """``steps.png``: the desired step over time of every run (Figs. 7b and 9b), over the runs'
    span, with a cross where the servo stopped the pad (completed, failed or a safety stop)
    and how many completed in the title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(names), 1, figsize=(11, 3.0 * len(names)), sharex=True,
                             constrained_layout=True, squeeze=False)
    for ax, n in zip(axes[:, 0], names):
        ends = []
        for k, seed in enumerate(seeds):
            table = read_steps(out / n / f"seed-{seed}")
            if table is None or not len(table.t):
                continue
            line, = ax.plot(table.t, table.step, lw=0.9, ls=STYLES[k % len(STYLES)],
                            label=f"seed {seed}")
            if table.halt is not None:
                ax.plot([table.t[table.halt]], [table.step[table.halt]], "x",
                        color=line.get_color(), ms=9, mew=2)
            ends.append((table.t[0], table.t[-1]))
        ax.axhline(runs[n][0]["steps_total"], color="0.5", ls=":", lw=0.8)
        if ends:
            ax.set_xlim(min(a for a, _ in ends), max(b for _, b in ends))
        done = sum(bool(r.get("completed")) for r in runs[n])
        ax.set_title(f"{n}: {done} / {len(runs[n])} completed (x: the servo stopped the pad; "
                     f"dotted: {runs[n][0]['steps_total']} steps)", fontsize=9)
        ax.set_ylabel("desired step")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8, ncol=min(len(seeds), 6))
    axes[-1, 0].set_xlabel("sim time [s]")
    fig.savefig(out / "steps.png", dpi=100)
    plt.close(fig)
    return ["steps.png"]
