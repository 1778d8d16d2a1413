"""The regulation study's figure: each Jacobian's convergence basin (computing:
:mod:`tactile_servo.studies.regulation`)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_basins"]


def plot_basins(rows: list[dict], spec, path: Path) -> None:
    """One panel per taught step and plane (y-z, y-roll), dynamic and fixed side by side: a
    filled marker where the pad converged, an open one where it did not."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(step, plane) for step in spec.steps for plane in ("z", "roll")]
    fig, axes = plt.subplots(len(spec.steps), 2, figsize=(11, 3.6 * len(spec.steps)),
                             squeeze=False, constrained_layout=True)
    for ax, (step, plane) in zip(axes.ravel(), panels):
        scale, unit = (1e3, "mm") if plane == "z" else (1e3, "mrad")
        for update, dx, colour, label in ((True, -0.15, "C0", "dynamic"),
                                          (False, 0.15, "C3", "fixed")):
            mine = [r for r in rows if r["step"] == step and r["plane"] == plane and
                    r["update"] == update]
            y = np.array([1e3 * r["dy"] for r in mine]) + dx
            d2 = np.array([scale * r["d2"] for r in mine])
            ok = np.array([r["converged"] for r in mine], dtype=bool)
            n = int(ok.sum())
            ax.scatter(y[ok], d2[ok], c=colour, marker="o", s=40,
                       label=f"{label}: converged {n} of {len(mine)}")
            ax.scatter(y[~ok], d2[~ok], facecolors="none", edgecolors=colour, marker="o", s=40)
        ax.axhline(0, color="0.7", lw=0.6)
        ax.axvline(0, color="0.7", lw=0.6)
        ax.set_xlabel("start offset along y [mm]")
        ax.set_ylabel(f"start offset in {plane} [{unit}]")
        ax.set_title(f"taught step {step}: y-{plane}")
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(alpha=0.3)
    fig.suptitle("Regulation to one taught image: filled = converged "
                 f"(y {1e3 * spec.tolerance[0]:g} mm, z {1e3 * spec.tolerance[1]:g} mm, roll "
                 f"{1e3 * spec.tolerance[2]:g} mrad after {spec.duration_s:g} s)")
    fig.savefig(path, dpi=100)
    plt.close(fig)
