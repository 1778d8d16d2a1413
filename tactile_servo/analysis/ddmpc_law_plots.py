"""The figure of ``tactile-servo ddmpc-law``: where the DDMPC's law lets the outputs' noise into
the command, and what its data predict for an input step against the plant. Plotting only: the
numbers come from :mod:`tactile_servo.tools.ddmpc_law`'s report."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_law"]

OUTPUT_NAMES = ("position", "velocity", "lateral position", "lateral velocity")


def plot_law(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    law, predictor = report["law"], report["predictor"]
    panels = 1 + (2 if predictor else 0)
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.2), constrained_layout=True)
    axes = np.atleast_1d(axes)
    f = np.array(law["response_hz"])
    gain = np.array(law["response_gain"])  # (F, m, p)
    ax = axes[0]
    for j in range(gain.shape[2]):
        unit = "rad/m" if j % 2 == 0 else "rad/(m/s)"
        ax.loglog(f, gain[:, 0, j], label=f"from the {OUTPUT_NAMES[j]} [{unit}]")
    low, high = law["noise_band_hz"]
    ax.axvspan(low, high, color="0.9", label="the FIR velocity's noise band")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("gain to the (first) input")
    ax.set_title("the law (no limit active)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    if predictor:
        rate = report["dataset"]["rate_hz"]
        k = np.arange(1, predictor["samples"] + 1) / rate * 1e3
        for ax, j, scale, unit in ((axes[1], 0, 1e3, "mm"), (axes[2], 1, 1e3, "mm/s")):
            meas = np.array(predictor["plant_measured"])[:, j] * scale
            se = np.array(predictor["plant_measured_se"])[:, j] * scale
            ax.fill_between(k, meas - 2 * se, meas + 2 * se, color="C0", alpha=0.2)
            ax.plot(k, meas, "C0", label="plant, as the skin measures it")
            ax.plot(k, np.array(predictor["plant_truth"])[:, j] * scale, "k--", lw=1,
                    label="plant, truth")
            ax.plot(k, np.array(predictor["predicted"])[:, j] * scale, "C3",
                    label="the DDMPC's data predict")
            err = predictor["relative_error_measured"][j]
            ax.set_title(f"{OUTPUT_NAMES[j]} after a {1e3 * predictor['amplitude_rad']:g} mrad "
                         f"step (error {err:.2f})", fontsize=9)
            ax.set_xlabel("time after the step [ms]")
            ax.set_ylabel(f"{OUTPUT_NAMES[j]} [{unit}]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.savefig(path, dpi=100)
    plt.close(fig)
