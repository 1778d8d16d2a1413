"""The calibration map's figure (:mod:`tactile_servo.bench.calibration_map`): a phase diagram of
where each controller keeps the bottle, from the map's summary alone."""
from __future__ import annotations

from pathlib import Path

__all__ = ["plot_phase_diagram"]


def _cases(spec: dict) -> list[tuple[str, str]]:
    """(label, key) of the diagram's rows, bottom up: undisturbed, the file's pushes, the ladder."""
    return ([("undisturbed", "undisturbed"), ("file's pushes", "pushes")]
            + [(f"push {size:g} N s", f"{size:g}") for size in spec["ladder_n_s"]])


def _kept_share(summary: dict | None, key: str, seeds: int) -> float | None:
    if summary is None:
        return None
    if key in ("undisturbed", "pushes"):
        case = summary[key]
        return case["kept"] / case["runs"] if case["runs"] else None
    return summary["ladder"]["kept_per_size"][key] / seeds


def plot_phase_diagram(result: dict, path: Path) -> None:
    """One panel per arm lag: read-out scale across, the cases up; each cell's left half is the
    PID, its right half the DDMPC, coloured by the share of seeds that kept the bottle (grey:
    no data). Above each column the FIR noise figure and the claims that hold there."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    spec = result["spec"]
    lags, scales, seeds = spec["lags_s"], spec["scales"], len(spec["seeds"])
    cases = _cases(spec)
    cmap = plt.get_cmap("RdYlGn")
    fig, axes = plt.subplots(1, len(lags), figsize=(3.2 + 2.0 * len(scales) * len(lags) / 2, 6.5),
                             sharey=True, constrained_layout=True, squeeze=False)
    by_point = {(p["scale"], p["lag_s"]): p for p in result["points"]}
    for ax, lag in zip(axes[0], lags):
        for i, s in enumerate(scales):
            p = by_point[(s, lag)]
            for j, (_, key) in enumerate(cases):
                for half, name in enumerate(("pid", "ddmpc")):
                    share = _kept_share(p["controllers"].get(name), key, seeds)
                    colour = "0.8" if share is None else cmap(share)
                    ax.add_patch(Rectangle((i - 0.45 + 0.45 * half, j - 0.45), 0.45, 0.9,
                                           facecolor=colour, edgecolor="white",
                                           hatch="//" if share is None else None))
            fir = p["fir_noise"]
            held = "".join(k for k, ok in sorted(p["claims"].items()) if ok)
            ax.text(i, len(cases) - 0.3, f"{'-' if fir is None else f'{fir:.2f}'}\n"
                                         f"{held or '-'}{' *' if len(held) == 4 else ''}",
                    ha="center", va="bottom", fontsize=8)
        ax.set_xlim(-0.6, len(scales) - 0.4)
        ax.set_ylim(-0.6, len(cases) + 0.9)
        ax.set_xticks(range(len(scales)), [f"{s:g}" for s in scales])
        ax.set_xlabel("read-out scale s")
        ax.set_title(f"arm lag {1e3 * lag:g} ms", fontsize=10)
        ax.set_yticks(range(len(cases)), [label for label, _ in cases])
    fig.suptitle("Where each controller keeps the bottle\n(cell: left PID, right DDMPC; colour: "
                 "share of seeds kept)\nabove: FIR noise / signal, the claims that hold "
                 "(* all four)", fontsize=9)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, 1))
    fig.colorbar(sm, ax=axes[0].tolist(), shrink=0.6, label="share of seeds kept")
    fig.savefig(path, dpi=100)
    plt.close(fig)
