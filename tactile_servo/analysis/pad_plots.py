"""The pad scenario's figures (paper 001): the run (Figs. 7 and 9-like), desired against observed
images (Figs. 8 and 10-like), a teach run's images; and ``steps.csv``. Computing is in
:mod:`tactile_servo.analysis.pad`."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactile_servo.analysis.demonstration import teach_frames
from tactile_servo.analysis.pad import (HALTS, STEPS_FILE, PadSeries, demonstration,
                                       ncc_threshold, poses)
from tactile_servo.core.pad.jacobian_servo import Demonstration
from tactile_servo.spec.experiment import Experiment

__all__ = ["PadFigure", "run_figure", "plot"]


@dataclass(frozen=True)
class PadFigure:
    """What the pad's ``run.png`` shows beyond the series (computed here, drawn by
    :func:`plot`): the run's span, the step switch's NCC threshold, where the servo stopped the
    pad and why (None: still following at the end), and the title's steps."""

    span_s: tuple[float, float]
    ncc_threshold: float
    halted: tuple[float, str] | None
    steps_matched: int
    steps_total: int


def run_figure(s: PadSeries, exp: Experiment, overrides: dict | None = None,
               demo: Demonstration | None = None) -> PadFigure:
    """:class:`PadFigure` of a servo run (``demo``: its demonstration, if already loaded)."""
    overrides = overrides or {}
    demo = demo if demo is not None else demonstration(exp, overrides)
    threshold = ncc_threshold(exp, overrides)
    halted = next(((float(r["t"]), r["status"]) for r in s.status if r["status"] in HALTS),
                  None)
    matched = max((int(r["step"]) for r in s.status), default=0)
    return PadFigure((s.start_s, s.end_s), float(threshold), halted, matched, demo.steps)


def plot(s: PadSeries, exp: Experiment, seed: int, out: Path, overrides: dict | None = None,
         metrics: dict | None = None) -> PadFigure | None:
    """``run.png`` (Figs. 7 and 9: NCC and step index over time, with the pad's pose against
    the taught pose of the desired step, and the contact force) and ``images.png`` (Figs. 8
    and 10: desired against observed pressure images at chosen steps, with the poses); a teach
    run: ``teach.png``, its images along the traverse. Returns what ``run.png`` drew (a teach
    run: None). ``metrics`` is accepted as the other scenarios' plots take it (unused)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    overrides = overrides or {}
    out.mkdir(parents=True, exist_ok=True)
    if exp.run.demonstration.enabled:
        frames = teach_frames(s, exp, overrides)
        picks = frames[np.linspace(0, len(frames) - 1, 6).astype(int)] if frames.size else []
        fig, axes = plt.subplots(1, max(len(picks), 1), figsize=(14, 3), constrained_layout=True)
        for ax, i in zip(np.atleast_1d(axes), picks):
            ax.imshow(s.images[i], cmap="viridis", vmin=0)
            ax.set_title(f"step {int(np.searchsorted(frames, i))}, y = "
                         f"{1e3 * s.q[min(i, len(s.q) - 1), 0]:.1f} mm", fontsize=9)
            ax.set_xticks([]), ax.set_yticks([])
        fig.suptitle(f"{exp.name}: taught pressure images [kPa] (columns along y)")
        fig.savefig(out / "teach.png", dpi=100)
        plt.close(fig)
        return None
    demo = demonstration(exp, overrides)
    f = run_figure(s, exp, overrides, demo)
    t = np.array([r["t"] for r in s.status])
    steps = np.array([int(r["step"]) for r in s.status])
    ncc = np.array([float(r["ncc"]) for r in s.status])
    threshold = f.ncc_threshold
    measured = poses(s.q)
    taught = poses(demo.taught_poses[np.clip(steps, 0, demo.steps - 1)]) if len(steps) \
        else np.zeros((0, 3))
    fig, axes = plt.subplots(5, 1, figsize=(11, 12), sharex=True, constrained_layout=True)
    axes[0].plot(t, ncc, "C0-", lw=0.7, label="NCC with the desired step")
    axes[0].axhline(threshold, color="C3", ls="--", lw=0.8, label=f"threshold {threshold:g}")
    finite = ncc[np.isfinite(ncc)]  # a run with no image matched has none
    axes[0].set_ylim(min(0.5, finite.min()) if len(finite) else 0.5, 1.01)
    axes[0].set_ylabel("NCC")
    axes[1].plot(t, steps, "C1-", lw=1.0, label="desired step")
    axes[1].axhline(demo.steps, color="0.5", ls=":", lw=0.8, label=f"{demo.steps} steps")
    axes[1].set_ylabel("step")
    for ax, k, unit, scale in ((axes[2], 0, "y [mm]", 1e3), (axes[3], 2, "roll [mrad]", 1e3)):
        ax.plot(s.t_joints, scale * measured[:, k], "k-", lw=1.2, label="pad (measured)")
        if len(t):
            ax.plot(t, scale * taught[:, k], "C2--", lw=1.0, label="taught pose of the step")
        ax.set_ylabel(unit)
    axes[4].plot(s.t_contact, s.force_n, "C4-", lw=0.8, label="contact force (truth)")
    axes[4].set_ylabel("force [N]")
    axes[4].set_xlabel("sim time [s]")
    halted = f.halted  # where the servo stopped the pad (completed, failed, a safety stop)
    for ax in axes:
        if halted is not None:
            ax.axvline(halted[0], color="C3", lw=1.5)
        if f.span_s[1] > f.span_s[0]:
            ax.set_xlim(*f.span_s)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    if halted is not None:
        axes[0].annotate(halted[1], (halted[0], 0.98), xycoords=("data", "axes fraction"),
                         fontsize=8, color="C3", va="top", ha="right", rotation=90)
    end = f", {halted[1]} at {halted[0]:.2f} s" if halted is not None else ", still following"
    axes[0].set_title(f"{exp.name}, seed {seed}: {f.steps_matched} of {f.steps_total} steps "
                      f"matched{end}")
    fig.savefig(out / "run.png", dpi=100)
    plt.close(fig)
    _plot_images(s, demo, t, steps, measured, exp, out)
    with open(out / STEPS_FILE, "w") as table:  # for tables and comparisons without the bag
        table.write("t_s,step,ncc,status\n")
        table.writelines(f"{r['t']:.9f},{r['step']},{r['ncc']},{r['status']}\n"
                         for r in s.status)
    return f


def _plot_images(s, demo, t, steps, measured, exp, out):
    """Desired (top) against observed (bottom) images where chosen steps were matched."""
    import matplotlib.pyplot as plt

    reached = int(steps.max()) if len(steps) else 0
    if reached < 1:
        return
    chosen = sorted(set(np.linspace(1, reached, 5).astype(int)))
    fig, axes = plt.subplots(2, len(chosen), figsize=(3 * len(chosen), 5.5), squeeze=False,
                             constrained_layout=True)
    taught = poses(demo.taught_poses)
    vmax = float(demo.images.max())
    for j, step in enumerate(chosen):
        i = int(np.argmax(steps >= step))  # the image that matched step - 1
        frame = int(np.clip(np.searchsorted(s.t_image, t[i]), 0, len(s.t_image) - 1))
        pose = measured[int(np.clip(np.searchsorted(s.t_joints, t[i]), 0, len(measured) - 1))]
        tp = taught[step - 1]
        axes[0, j].imshow(demo.images[step - 1], cmap="viridis", vmin=0, vmax=vmax)
        axes[0, j].set_title(f"desired step {step - 1}\ny {1e3 * tp[0]:.1f} mm, z "
                             f"{1e3 * tp[1]:.2f} mm, roll {1e3 * tp[2]:.1f} mrad", fontsize=8)
        axes[1, j].imshow(s.images[frame], cmap="viridis", vmin=0, vmax=vmax)
        axes[1, j].set_title(f"observed at {t[i]:.2f} s\ny {1e3 * pose[0]:.1f} mm, z "
                             f"{1e3 * pose[1]:.2f} mm, roll {1e3 * pose[2]:.1f} mrad",
                             fontsize=8)
        for ax in axes[:, j]:
            ax.set_xticks([]), ax.set_yticks([])
    fig.suptitle(f"{exp.name}: desired (top) and observed (bottom) pressure [kPa, 0-{vmax:.1f}]")
    fig.savefig(out / "images.png", dpi=100)
    plt.close(fig)
