"""The bottle scenario's figures (paper 000): the run (Figs. 7-9-like), the tactile velocity
(Fig. 4-like) and the DDMPC's solver over time. Computing is in
:mod:`tactile_servo.analysis.bottle` and :mod:`tactile_servo.analysis.velocity_noise`."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactile_servo.analysis.bottle import (BottleSeries, acted_pushes, fault_spans,
                                          push_schedule, reference, score)
from tactile_servo.analysis.velocity_noise import VelocityNoise, velocity_noise
from tactile_servo.core.robot import ARM_JOINT_NAMES
from tactile_servo.spec.bottle_nodes import TactileFeaturesParams
from tactile_servo.spec.experiment import Experiment

__all__ = ["RunFigure", "run_figure", "plot", "report_figures", "plot_velocity_noise",
           "plot_ddmpc_status"]


@dataclass(frozen=True)
class RunFigure:
    """What ``run.png`` shows beyond the series (computed here, drawn by :func:`plot`): the span
    the run covers, the pushes that acted in it (time [s], impulse [N s], + towards the
    wrist), the set point, where the bottle fell (None: kept), and the title's metrics."""

    span_s: tuple[float, float]
    pushes: list[tuple[float, float]]
    reference_m: float
    fell_at_s: float | None
    rms_error_m: float
    max_error_m: float


def run_figure(s: BottleSeries, exp: Experiment, overrides: dict | None = None,
               metrics: dict | None = None) -> RunFigure:
    """:class:`RunFigure` of a run (``metrics``: its scores, else computed here)."""
    m = metrics or score(s, exp, seed=0, duration_s=s.end_s - s.start_s, wall_time_s=0.0,
                         overrides=overrides)
    span = (s.start_s, s.end_s)
    fell_at = span[0] + m["time_on_skin_s"] if m.get("bottle_fell") else None
    return RunFigure(span, acted_pushes(push_schedule(exp, overrides), span, fell_at),
                     reference(exp, overrides), fell_at,
                     float(m["rms_position_error_m"]), float(m["max_abs_position_error_m"]))


def plot(s: BottleSeries, exp: Experiment, seed: int, out: Path,
         overrides: dict | None = None, metrics: dict | None = None) -> RunFigure:
    """``run.png``, Figs. 7-9-like: position error, velocity, alpha, joint commands over the
    run's own span, with the pushes that acted, the set point and a marker where the bottle
    fell. Returns what it drew (:class:`RunFigure`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = run_figure(s, exp, overrides, metrics)
    ref = f.reference_m
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True, constrained_layout=True)
    ax = axes[0]
    if len(s.t_features):
        # the features' position means nothing without contact: left out there
        c = np.where(s.in_contact, s.c_meas, np.nan)
        ax.plot(s.t_features, 1e3 * (c - ref), "C1-", lw=0.6, label="measured e_c (features)")
    ax.plot(s.t_truth, 1e3 * (s.c_true - ref), "k-", lw=1.5, label="true e_c")
    ax.axhline(0.0, color="C2", lw=0.8, label=f"c_ref = {1e3 * ref:g} mm")
    ax.set_ylabel("e_c = c - c_ref [mm]\n(> 0: towards the wrist)")
    ax = axes[1]
    if len(s.t_features):
        ax.plot(s.t_features, 1e3 * np.where(s.in_contact, s.v_meas, np.nan), "C1-", lw=0.6,
                label="measured dc/dt")
    ax.plot(s.t_truth, 1e3 * s.v_true, "k-", lw=1.5, label="true dc/dt")
    ax.set_ylabel("velocity [mm/s]")
    ax = axes[2]
    ax.plot(s.t_tilt, 1e3 * s.alpha, "C0-", lw=0.8, label="alpha command")
    ax.set_ylabel("alpha [mrad]")
    ax = axes[3]
    styles = ["-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1))]
    for i, name in enumerate(ARM_JOINT_NAMES[:5]):  # the wrist is held
        if s.q_command.ndim == 2 and s.q_command.shape[1] > i and len(s.q_command):
            q = s.q_command[:, i]
            ax.plot(s.t_command, 1e3 * (q - q[0]), ls=styles[i], lw=1.0,
                    label=f"{name} (from {q[0]:+.2f} rad)")
    ax.set_ylabel("joint command - first [mrad]")
    ax.set_xlabel("sim time [s]")
    spans = fault_spans(s)
    for ax in axes:
        for t, impulse in f.pushes:
            ax.axvline(t, color="0.6", ls="--", lw=0.8)
        if f.fell_at_s is not None:
            ax.axvline(f.fell_at_s, color="C3", lw=1.5)
        for start, end, _ in spans:
            ax.axvspan(start, max(end, start + 0.02), color="C3", alpha=0.15, lw=0)
        ax.grid(alpha=0.3)
        if f.span_s[1] > f.span_s[0]:
            ax.set_xlim(*f.span_s)
        if ax.get_legend_handles_labels()[0]:  # a bag cut before a panel's first sample: none
            ax.legend(loc="upper right", fontsize=8)
    for t, impulse in f.pushes:
        axes[0].annotate(f"push {impulse:+g} N s", (t, 0.02), xycoords=("data", "axes fraction"),
                         fontsize=7, color="0.35", rotation=90)
    if f.fell_at_s is not None:
        axes[0].annotate("fell", (f.fell_at_s, 0.98), xycoords=("data", "axes fraction"),
                         fontsize=8, color="C3", va="top", ha="right", rotation=90)
    for start, _, kind in spans:
        axes[0].annotate(kind, (start, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                         color="C3", va="top", rotation=90)
    faults = ", shaded: injected faults" if spans else ""
    outcome = f"fell at {f.fell_at_s:.2f} s" if f.fell_at_s is not None else "kept"
    axes[0].set_title(f"{exp.name}, seed {seed}: {outcome}, RMS e_c {1e3 * f.rms_error_m:.1f} "
                      f"mm, max {1e3 * f.max_error_m:.1f} mm (dashed: pushes{faults})")
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "run.png", dpi=100)
    plt.close(fig)
    return f


def report_figures(s: BottleSeries, exp: Experiment, seed: int, out: Path,
                   overrides: dict | None = None) -> None:
    """The report's figures beyond :func:`plot` (``tactile-servo analyze`` and the graph
    runner; not made for every in-process sweep run): ``velocity_noise.png`` (Fig. 4-like,
    with the run's FIR) and, for a DDMPC run, ``ddmpc_status.png`` (the solver over time)."""
    v = exp.config("tactile_features", TactileFeaturesParams, sets=overrides).velocity
    try:
        vn = velocity_noise(s, v.fir_order, v.fir_cutoff_hz, v.nominal_rate_hz)
    except ValueError:
        vn = None  # never long enough in contact for the filter: no figure
    if vn is not None:
        plot_velocity_noise(vn, out / "velocity_noise.png",
                            f"{exp.name}, seed {seed}: tactile velocity (Fig. 4-like)")
    if s.ddmpc_status:
        plot_ddmpc_status(s.ddmpc_status, out / "ddmpc_status.png", f"{exp.name}, seed {seed}")


def plot_ddmpc_status(rows: list[dict], path: Path, title: str) -> None:
    """The DDMPC's solver per control instant: solve time, iterations, and the instants whose
    step was not a solution (by status)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([r["t"] for r in rows])
    fig, axes = plt.subplots(3, 1, figsize=(11, 6), sharex=True, constrained_layout=True)
    axes[0].plot(t, [float(r["solve_time_ms"]) for r in rows], "C0.", ms=2)
    axes[0].set_ylabel("solve time [ms]")
    axes[1].plot(t, [int(r["iterations"]) for r in rows], "C2.", ms=2)
    axes[1].set_ylabel("iterations")
    statuses = sorted({r["status"] for r in rows})
    level = {name: i for i, name in enumerate(statuses)}
    ok = np.array([bool(r["ok"]) for r in rows])
    y = np.array([level[r["status"]] for r in rows])
    axes[2].plot(t[ok], y[ok], "C0|", ms=6, label="solution")
    axes[2].plot(t[~ok], y[~ok], "C3|", ms=8, label="fallback")
    axes[2].set_yticks(range(len(statuses)), statuses, fontsize=7)
    axes[2].set_ylabel("status")
    axes[2].set_xlabel("sim time [s]")
    axes[2].legend(fontsize=8, loc="upper right")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title(f"{title}: DDMPC solver status")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_velocity_noise(vn: VelocityNoise, path: Path, title: str = "") -> None:
    """Fig. 4-like: the tactile velocity from raw differences, after the FIR, and the truth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4), constrained_layout=True)
    ax.plot(vn.t, 1e3 * vn.v_raw, color="0.75", lw=0.6,
            label=f"raw difference, eq. (2) (error {vn.raw_ratio:.2f} x signal RMS)")
    ax.plot(vn.t, 1e3 * vn.v_fir, "C0", lw=1.2,
            label=f"FIR (noise passed: {vn.fir_ratio:.2f} x signal RMS)")
    ax.plot(vn.t, 1e3 * vn.v_true, "k", lw=1.5, label="ground truth")
    lim = 4e3 * max(np.percentile(np.abs(vn.v_true), 99), 1e-6)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("dc/dt [mm/s]")
    ax.set_title(title or "tactile velocity on a rolling bottle (Fig. 4-like)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.savefig(path, dpi=100)
    plt.close(fig)
