"""The tracking-range study's figure, paper 001's Fig. 2 (computing:
:mod:`tactile_servo.studies.tracking_range`)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_tracking_range"]


def plot_tracking_range(rows: list[dict], name: str, path: Path) -> None:
    """Range tracked [mm] against where the Jacobian was taken [mm], the fixed one and the
    dynamic one started from it; the grey line is the rest of the path (all there is)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.2), constrained_layout=True)
    places = sorted({r["place_m"] for r in rows})
    rest = [next(r["rest_m"] for r in rows if r["place_m"] == p) for p in places]
    ax.plot(1e3 * np.array(places), 1e3 * np.array(rest), color="0.75", lw=4,
            label="the rest of the path")
    for update, colour, marker, label in ((False, "C3", "s", "fixed, taken there"),
                                          (True, "C0", "o", "dynamic, starting from it")):
        mine = sorted((r for r in rows if r["update"] == update), key=lambda r: r["place_m"])
        ax.plot([1e3 * r["place_m"] for r in mine], [1e3 * r["tracked_m"] for r in mine],
                marker=marker, color=colour, label=label)
    ax.set_xlabel("where the Jacobian was taken, along the path [mm]")
    ax.set_ylabel("range tracked from there [mm]")
    ax.set_title(f"{name}: how far a Jacobian taken at one place tracks (paper 001, Fig. 2)")
    ax.legend(loc="upper right")
    ax.set_ylim(bottom=0)
    fig.savefig(path, dpi=110)
    plt.close(fig)
