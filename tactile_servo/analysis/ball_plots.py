"""The ball scenario's figures: the run over time (``run.png``) and the contact point's path on
the skin's outline (``trajectory.png``). Computing is in :mod:`tactile_servo.analysis.ball`."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactile_servo.analysis.ball import reference_lateral, score
from tactile_servo.analysis.bottle import BottleSeries, acted_pushes, push_schedule, reference
from tactile_servo.core.skin_layout import SkinLayout
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.experiment import Experiment

__all__ = ["BallFigure", "run_figure", "plot", "plot_trajectory", "skin_outline"]

LAYOUT_PARAM = "tactile_features.layout_file"


def skin_outline(layout: SkinLayout) -> list[np.ndarray]:
    """The outline of the layout's cells in the skin frame [m], as closed polylines: each edge of
    a cell that has no neighbour cell across it."""
    mask, pitch = layout.mask, layout.pitch_m
    x0, y0 = layout.origin_m
    edges = []
    rows, cols = mask.shape
    for r in range(rows):
        for c in range(cols):
            if not mask[r, c]:
                continue
            x, y = x0 + r * pitch, y0 + c * pitch  # cell centre: rows along x, columns along y
            h = pitch / 2
            for dr, dc, seg in ((-1, 0, [(x - h, y - h), (x - h, y + h)]),
                                (1, 0, [(x + h, y - h), (x + h, y + h)]),
                                (0, -1, [(x - h, y - h), (x + h, y - h)]),
                                (0, 1, [(x - h, y + h), (x + h, y + h)])):
                rr, cc = r + dr, c + dc
                if not (0 <= rr < rows and 0 <= cc < cols and mask[rr, cc]):
                    edges.append(np.array(seg))
    return edges


def plot_trajectory(runs: list[tuple[str, BottleSeries]], layout: SkinLayout, ref: float,
                    ref_lateral: float, out_file: Path) -> None:
    """The true contact point's path of each run on the skin's outline, with the set point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4.2), constrained_layout=True)
    for seg in skin_outline(layout):
        ax.plot(1e3 * seg[:, 0], 1e3 * seg[:, 1], color="0.3", lw=1.0)
    for k, (label, s) in enumerate(runs):
        on = np.abs(s.gap) < 0.005
        ax.plot(1e3 * s.c_true[on], 1e3 * s.l_true[on], f"C{k}-", lw=0.8, label=label)
        if len(s.c_true):
            ax.plot(1e3 * s.c_true[0], 1e3 * s.l_true[0], f"C{k}o", ms=5)
    ax.plot(1e3 * ref, 1e3 * ref_lateral, "k+", ms=14, mew=2, label="set point")
    ax.set_aspect("equal")
    ax.set_xlabel("along the forearm, skin x [mm]")
    ax.set_ylabel("across, skin y [mm]")
    ax.set_title("contact point on the forearm skin (ground truth; o: start)")
    ax.grid(alpha=0.3)
    if len(runs) <= 8:
        ax.legend(loc="upper right", fontsize=8)
    else:
        ax.set_title(f"contact point on the forearm skin, {len(runs)} runs (ground truth; "
                     f"o: start; +: set point)")
    fig.savefig(out_file, dpi=120)
    plt.close(fig)


@dataclass(frozen=True)
class BallFigure:
    """What the ball's ``run.png`` shows beyond the series (computed here, drawn by
    :func:`plot`): the run's span, the pushes that acted (time [s], impulse along and across
    [N s], + towards the wrist and skin +y), both set points, where the ball left the skin
    (None: kept) and the title's metrics."""

    span_s: tuple[float, float]
    pushes: list[tuple[float, float, float]]
    reference_m: float
    reference_lateral_m: float
    fell_at_s: float | None
    rms_along_m: float
    rms_across_m: float


def run_figure(s: BottleSeries, exp: Experiment, overrides: dict | None = None,
               metrics: dict | None = None) -> BallFigure:
    """:class:`BallFigure` of a run (``metrics``: its scores, else computed here)."""
    m = metrics or score(s, exp, seed=0, duration_s=s.end_s - s.start_s, wall_time_s=0.0,
                         overrides=overrides)
    span = (s.start_s, s.end_s)
    fell_at = span[0] + m["time_on_skin_s"] if m.get("fell") else None
    schedule = push_schedule(exp, overrides, ("impulses_x_n_s", "impulses_y_n_s"))
    return BallFigure(span, acted_pushes(schedule, span, fell_at), reference(exp, overrides),
                      reference_lateral(exp, overrides), fell_at, float(m["rms_along_m"]),
                      float(m["rms_across_m"]))


def plot(s: BottleSeries, exp: Experiment, seed: int, out: Path,
         overrides: dict | None = None, metrics: dict | None = None) -> BallFigure:
    """``run.png``: the errors along and across and both commands over the run's own span, with
    the pushes that acted, the set points and a marker where the ball fell;
    ``trajectory.png``. Returns what ``run.png`` drew."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = run_figure(s, exp, overrides, metrics)
    ref, ref_l = f.reference_m, f.reference_lateral_m
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True, constrained_layout=True)
    ax = axes[0]
    if len(s.t_features):
        ax.plot(s.t_features, 1e3 * (s.c_meas - ref), "C1-", lw=0.6, label="measured e_c")
    ax.plot(s.t_truth, 1e3 * (s.c_true - ref), "k-", lw=1.4, label="true e_c (along)")
    ax.axhline(0.0, color="C2", lw=0.8, label=f"c_ref = {1e3 * ref:g} mm")
    ax.set_ylabel("e_c = c - c_ref [mm]\n(> 0: towards the wrist)")
    ax = axes[1]
    if len(s.t_features):
        ax.plot(s.t_features, 1e3 * (s.l_meas - ref_l), "C1-", lw=0.6, label="measured e_l")
    ax.plot(s.t_truth, 1e3 * (s.l_true - ref_l), "k-", lw=1.4, label="true e_l (across)")
    ax.axhline(0.0, color="C2", lw=0.8, label=f"l_ref = {1e3 * ref_l:g} mm")
    ax.set_ylabel("e_l = l - l_ref [mm]\n(> 0: skin +y)")
    ax = axes[2]
    ax.plot(s.t_tilt, 1e3 * s.alpha, "C0-", lw=0.8, label="pitch command")
    if len(s.roll) == len(s.t_tilt):
        ax.plot(s.t_tilt, 1e3 * s.roll, "C2--", lw=0.8, label="roll command")
    ax.set_ylabel("command [mrad]")
    ax.set_xlabel("sim time [s]")
    for ax in axes:
        for t, _, _ in f.pushes:
            ax.axvline(t, color="0.6", ls="--", lw=0.8)
        if f.fell_at_s is not None:
            ax.axvline(f.fell_at_s, color="C3", lw=1.5)
        if f.span_s[1] > f.span_s[0]:
            ax.set_xlim(*f.span_s)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=8)
    for t, x, y in f.pushes:
        axes[0].annotate(f"push {x:+g}, {y:+g} N s", (t, 0.02),
                         xycoords=("data", "axes fraction"), fontsize=7, color="0.35",
                         rotation=90)
    if f.fell_at_s is not None:
        axes[0].annotate("fell", (f.fell_at_s, 0.98), xycoords=("data", "axes fraction"),
                         fontsize=8, color="C3", va="top", ha="right", rotation=90)
    outcome = f"fell at {f.fell_at_s:.2f} s" if f.fell_at_s is not None else "kept"
    axes[0].set_title(f"{exp.name}, seed {seed}: {outcome}, RMS along {1e3 * f.rms_along_m:.1f}"
                      f" mm, across {1e3 * f.rms_across_m:.1f} mm (dashed: pushes, their impulse "
                      f"along, across)")
    fig.savefig(out / "run.png", dpi=110)
    plt.close(fig)
    layout = SkinLayout.load(resolve_config_path(
        exp.param(LAYOUT_PARAM, "skin/forearm_layout.yaml", overrides)))
    plot_trajectory([(f"{exp.run.controller} seed {seed}", s)], layout, ref, ref_l,
                    out / "trajectory.png")
    return f
