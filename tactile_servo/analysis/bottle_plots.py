"""The bottle scenario's figures (paper 000): the run (Figs. 7-9-like), the tactile velocity
(Fig. 4-like) and the DDMPC's solver over time. Computing is in
:mod:`tactile_servo.analysis.bottle` and :mod:`tactile_servo.analysis.velocity_noise`."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from tactile_servo.analysis.bottle import BottleSeries, disturbance_times, fault_spans, reference
from tactile_servo.analysis.velocity_noise import VelocityNoise, velocity_noise
from tactile_servo.core.robot import ARM_JOINT_NAMES
from tactile_servo.spec.bottle_nodes import TactileFeaturesParams
from tactile_servo.spec.experiment import Experiment

__all__ = ["plot", "report_figures", "plot_velocity_noise", "plot_ddmpc_status"]


def plot(s: BottleSeries, exp: Experiment, seed: int, out: Path,
         overrides: dict | None = None) -> None:
    """``run.png``, Figs. 7-9-like: position error, velocity, alpha, joint commands over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = reference(exp, overrides)
    pushes = disturbance_times(exp, overrides)
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True, constrained_layout=True)
    ax = axes[0]
    if len(s.t_features):
        ax.plot(s.t_features, 1e3 * (s.c_meas - ref), "C1-", lw=0.6,
                label="measured e_c (features)")
    ax.plot(s.t_truth, 1e3 * (s.c_true - ref), "k-", lw=1.5, label="true e_c")
    ax.set_ylabel("position error [mm]")
    ax = axes[1]
    if len(s.t_features):
        ax.plot(s.t_features, s.v_meas, "C1-", lw=0.6, label="measured dc/dt")
    ax.plot(s.t_truth, s.v_true, "k-", lw=1.5, label="true dc/dt")
    ax.set_ylabel("velocity [m/s]")
    ax = axes[2]
    ax.plot(s.t_tilt, np.degrees(s.alpha), "C0-", lw=0.8, label="alpha command")
    ax.set_ylabel("alpha [deg]")
    ax = axes[3]
    for i, name in enumerate(ARM_JOINT_NAMES[:5]):  # the wrist is held
        if s.q_command.ndim == 2 and s.q_command.shape[1] > i:
            ax.plot(s.t_command, s.q_command[:, i], lw=0.8, label=name)
    ax.set_ylabel("joint command [rad]")
    ax.set_xlabel("sim time [s]")
    spans = fault_spans(s)
    for ax in axes:
        for t in pushes:
            ax.axvline(t, color="0.6", ls="--", lw=0.8)
        for start, end, _ in spans:
            ax.axvspan(start, max(end, start + 0.02), color="C3", alpha=0.15, lw=0)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:  # a bag cut before a panel's first sample: none
            ax.legend(loc="upper right", fontsize=8)
    for start, _, kind in spans:
        axes[0].annotate(kind, (start, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                         color="C3", va="top", rotation=90)
    faults = ", shaded: injected faults" if spans else ""
    axes[0].set_title(f"{exp.name}, seed {seed} (dashed: pushes{faults})")
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "run.png", dpi=100)
    plt.close(fig)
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
