"""The pad scenario (paper 001) read back: series, metrics, plots (and ``steps.csv``), and a teach
run's demonstration.

Series come from a bag (:func:`series_from_bag`, decoded with the project's codecs) or from the
in-process loop (:class:`PadSeriesRecorder`); :func:`score` and :func:`plot` take either. Poses
are the pad face's (y, z, roll) by forward kinematics of the joint positions
(:class:`tactile_servo.core.pad_ik.PadIk`), the taught ones included: the demonstration keeps
the stages' measured positions of the teach run.

Metrics of a servo run (``metrics.json``):

* ``steps_total``, ``steps_matched``, ``failed_step`` (null when all matched), ``final_status``;
* ``time_to_complete_s``: from the first image to the one that matched the last step (null if
  not complete); ``teach_duration_s`` = steps / demonstration rate, and their ratio;
* ``ncc_at_switch``: min and median of the NCC at which steps were matched;
* ``path_error_m``: at each match, the face's y-z distance from the taught pose of the step it
  matched (max, RMS); ``path_roll_error_rad`` the same for roll (max);
* ``max_contact_force_n``: the largest total contact force (ground truth).

A teach run (``experiment.demonstration.enabled``) instead reports its steps and duration;
:func:`cut_demonstration` writes its demonstration file.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tactile_servo.experiment_file import Experiment

__all__ = ["PadSeries", "PadSeriesRecorder", "series_from_bag", "score", "plot",
           "cut_demonstration", "IMAGE_TOPIC", "JOINTS_TOPIC", "CONTACT_TOPIC", "TWIST_TOPIC",
           "STATUS_TOPIC"]

IMAGE_TOPIC = "/pad/image"
JOINTS_TOPIC = "/joint_states"
CONTACT_TOPIC = "/sim/pad_contact"
TWIST_TOPIC = "/pad/cmd_twist"
STATUS_TOPIC = "/controller/jacobian_status"
STEPS_FILE = "steps.csv"  # a servo run's step index and NCC per image (plot() writes it)


@dataclass
class PadSeries:
    """A run's time series, each sorted by its header stamps (sim time)."""

    t_image: np.ndarray
    images: np.ndarray  # (k, rows, cols) kPa
    t_joints: np.ndarray
    q: np.ndarray  # (k, 3) measured joint positions
    t_contact: np.ndarray
    force_n: np.ndarray  # total contact force (ground truth)
    t_twist: np.ndarray
    velocity: np.ndarray  # (k, 3) commanded pad velocity
    status: list[dict] = field(default_factory=list)  # per image, with "t"
    message_counts: dict[str, int] = field(default_factory=dict)

    @property
    def end_s(self) -> float:
        return float(self.t_joints[-1]) if len(self.t_joints) else 0.0

    @property
    def start_s(self) -> float:
        return float(self.t_joints[0]) if len(self.t_joints) else 0.0


class PadSeriesRecorder:
    """Collects a run's samples as they happen (the in-process loop; the bag reader)."""

    def __init__(self):
        self.images: list[tuple] = []
        self.joints: list[tuple] = []
        self.contact: list[tuple] = []
        self.twist: list[tuple] = []
        self.status: list[dict] = []
        self.counts: dict[str, int] = {}

    def series(self) -> PadSeries:
        def sort(rows):
            return sorted(rows, key=lambda r: r[0])  # stable: ties keep arrival order

        def arrays(rows, width):
            rows = sort(rows)
            t = np.array([r[0] for r in rows])
            values = np.array([r[1] for r in rows]) if rows else np.zeros((0,) + width)
            return t, values

        t_img, images = arrays(self.images, (0, 0))
        t_q, q = arrays(self.joints, (3,))
        t_f, f = arrays(self.contact, ())
        t_v, v = arrays(self.twist, (3,))
        return PadSeries(t_img, images, t_q, q, t_f, f, t_v, v,
                         sorted(self.status, key=lambda r: r["t"]), dict(self.counts))


def series_from_bag(bag: str | Path, info=None) -> PadSeries:
    """The run's series from its bag, in one pass (``info``: a
    :class:`~tactile_servo.analysis.BagInfo` to fill on the way)."""
    from tactile_servo.analysis import BagInfo, decoded_messages
    from tactile_servo.ros.messages import from_time, image_to_array

    info = BagInfo() if info is None else info
    rec = PadSeriesRecorder()
    rec.counts = info.counts
    wanted = {IMAGE_TOPIC, JOINTS_TOPIC, CONTACT_TOPIC, TWIST_TOPIC, STATUS_TOPIC}
    for topic, msg in decoded_messages(bag, wanted, info):
        t = from_time(msg.header.stamp)
        if topic == IMAGE_TOPIC:
            rec.images.append((t, image_to_array(msg).copy()))
        elif topic == JOINTS_TOPIC:
            rec.joints.append((t, list(msg.position)))
        elif topic == CONTACT_TOPIC:
            rec.contact.append((t, msg.wrench.force.z))
        elif topic == TWIST_TOPIC:
            tw = msg.twist
            rec.twist.append((t, [tw.linear.y, tw.linear.z, tw.angular.x]))
        else:
            values = {kv.key: kv.value for kv in msg.status[0].values}
            values["t"] = t
            rec.status.append(values)
    return rec.series()


@functools.lru_cache(maxsize=1)
def _pad_ik():
    """The pad's kinematics, loaded once (score and plot ask for poses several times)."""
    from tactile_servo.core.pad_ik import PadIk, PadIkConfig
    from tactile_servo.core.robot import pad_urdf_path

    return PadIk(pad_urdf_path(), PadIkConfig())


def _poses(q: np.ndarray) -> np.ndarray:
    ik = _pad_ik()
    return np.array([ik.pose(row) for row in np.atleast_2d(q)]) if len(q) else np.zeros((0, 3))


def demonstration_path(exp: Experiment, overrides: dict) -> str:
    """The demonstration the servo ran on (its parameter, after the run's overrides)."""
    from tactile_servo.pipeline import JacobianServoParams

    return exp.config("jacobian_servo", JacobianServoParams, sets=overrides).demonstration_file


def _teach_window(s: PadSeries, exp: Experiment, overrides: dict) -> tuple[float, float]:
    """The traverse in sim time: the teacher's motion starts at the first frame."""
    from tactile_servo.core.teach_motion import TeachMotion
    from tactile_servo.pipeline import PadTeacherParams

    teacher = exp.run.demonstration.teacher
    motion = TeachMotion(exp.config(teacher, PadTeacherParams, sets=overrides).motion)
    return motion.traverse_window(float(s.t_image[0]) if len(s.t_image) else 0.0)


def _teach_frames(s: PadSeries, exp: Experiment, overrides: dict) -> np.ndarray:
    start, end = _teach_window(s, exp, overrides)
    return np.flatnonzero((s.t_image > start + 1e-9) & (s.t_image <= end + 1e-9))


def cut_demonstration(exp: Experiment, overrides: dict, s: PadSeries, source: str,
                      target: Path) -> dict:
    """A teach run's demonstration (the traverse's frames, their measured joint positions as
    the taught poses), written to ``target``."""
    from tactile_servo.core.jacobian_servo import Demonstration

    frames = _teach_frames(s, exp, overrides)
    if frames.size < 2:
        raise ValueError(f"{exp.path}: the teach run recorded {frames.size} frames in its "
                         f"traverse window {_teach_window(s, exp, overrides)}")
    t = s.t_image[frames]
    index = np.searchsorted(s.t_joints, t)
    if np.any(index >= len(s.t_joints)) or not np.allclose(s.t_joints[index], t, atol=1e-9):
        raise ValueError("joint states missing for some of the teach frames")
    rate = float(np.round(1.0 / np.median(np.diff(t)), 6))
    demo = Demonstration(s.images[frames], rate, source, s.q[index])
    demo.save(target)
    return {"file": str(target.resolve()), "steps": demo.steps, "rate_hz": rate,
            "source": source}


def _force_stats(s: PadSeries) -> float | None:
    return float(s.force_n.max()) if len(s.force_n) else None


def score(s: PadSeries, exp: Experiment, *, seed: int, duration_s: float, wall_time_s: float,
          overrides: dict | None = None) -> dict:
    overrides = overrides or {}
    base = {"experiment": exp.name, "controller": exp.run.controller, "seed": seed,
            "duration_s": duration_s,
            "realtime_factor": duration_s / wall_time_s if wall_time_s > 0 else None,
            "max_contact_force_n": _force_stats(s), "message_counts": s.message_counts}
    if exp.run.demonstration.enabled:
        frames = _teach_frames(s, exp, overrides)
        rate = 1.0 / float(np.median(np.diff(s.t_image))) if len(s.t_image) > 1 else math.nan
        return {**base, "teach_steps": int(frames.size), "teach_duration_s": frames.size / rate}
    from tactile_servo.core.jacobian_servo import Demonstration
    from tactile_servo.paths import resolve_config_path

    demo = Demonstration.load(resolve_config_path(demonstration_path(exp, overrides)))
    steps = np.array([int(r["step"]) for r in s.status])
    status = [r["status"] for r in s.status]
    ncc = np.array([float(r["ncc"]) for r in s.status])
    t = np.array([r["t"] for r in s.status])
    switch = np.flatnonzero(np.diff(steps, prepend=0) > 0) if len(steps) else steps
    complete = "COMPLETE" in status
    failed = [int(r["step"]) for r in s.status if r["status"] == "FAILED"]
    out = {**base, "steps_total": demo.steps,
           "steps_matched": int(steps.max()) if len(steps) else 0,
           "completed": complete, "final_status": status[-1] if status else None,
           "failed_step": failed[0] if failed else None,
           "teach_duration_s": demo.steps / demo.rate_hz}
    out["time_to_complete_s"] = float(t[status.index("COMPLETE")] - t[0]) if complete else None
    out["time_ratio"] = (out["time_to_complete_s"] / out["teach_duration_s"]) if complete \
        else None
    out["ncc_at_switch"] = ({"min": float(ncc[switch].min()),
                             "median": float(np.median(ncc[switch]))} if switch.size else None)
    out["path_error_m"] = out["path_roll_error_rad"] = None
    if switch.size:
        index = np.clip(np.searchsorted(s.t_joints, t[switch]), 0, len(s.t_joints) - 1)
        measured = _poses(s.q[index])
        taught = _poses(demo.taught_poses[steps[switch] - 1])
        d = np.linalg.norm(measured[:, :2] - taught[:, :2], axis=1)
        out["path_error_m"] = {"max": float(d.max()), "rms": float(np.sqrt(np.mean(d**2)))}
        out["path_roll_error_rad"] = {"max": float(np.abs(measured[:, 2] - taught[:, 2]).max())}
    out["jacobian_updates"] = {k: sum(r["update"] == k for r in s.status)
                               for k in sorted({r["update"] for r in s.status})}
    return out


def plot(s: PadSeries, exp: Experiment, seed: int, out: Path, overrides: dict | None = None
         ) -> None:
    """``run.png`` (Figs. 7 and 9: NCC and step index over time, with the pad's pose against
    the taught pose of the desired step, and the contact force) and ``images.png`` (Figs. 8
    and 10: desired against observed pressure images at chosen steps, with the poses); a teach
    run: ``teach.png``, its images along the traverse."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    overrides = overrides or {}
    out.mkdir(parents=True, exist_ok=True)
    if exp.run.demonstration.enabled:
        frames = _teach_frames(s, exp, overrides)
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
        return
    from tactile_servo.core.jacobian_servo import Demonstration
    from tactile_servo.paths import resolve_config_path

    demo = Demonstration.load(resolve_config_path(demonstration_path(exp, overrides)))
    t = np.array([r["t"] for r in s.status])
    steps = np.array([int(r["step"]) for r in s.status])
    ncc = np.array([float(r["ncc"]) for r in s.status])
    threshold = exp.param("jacobian_servo.servo.sequencer.ncc_threshold", 0.9)
    measured = _poses(s.q)
    taught = _poses(demo.taught_poses[np.clip(steps, 0, demo.steps - 1)]) if len(steps) \
        else np.zeros((0, 3))
    fig, axes = plt.subplots(5, 1, figsize=(11, 12), sharex=True, constrained_layout=True)
    axes[0].plot(t, ncc, "C0-", lw=0.7, label="NCC with the desired step")
    axes[0].axhline(threshold, color="C3", ls="--", lw=0.8, label=f"threshold {threshold:g}")
    axes[0].set_ylim(min(0.5, np.nanmin(ncc) if len(ncc) else 0.5), 1.01)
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
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axes[0].set_title(f"{exp.name}, seed {seed}: {int(steps.max()) if len(steps) else 0} of "
                      f"{demo.steps} steps matched")
    fig.savefig(out / "run.png", dpi=100)
    plt.close(fig)
    _plot_images(s, demo, t, steps, measured, exp, out)
    with open(out / STEPS_FILE, "w") as f:  # for tables and comparisons without the bag
        f.write("t_s,step,ncc,status\n")
        f.writelines(f"{r['t']:.9f},{r['step']},{r['ncc']},{r['status']}\n" for r in s.status)


def _plot_images(s, demo, t, steps, measured, exp, out):
    """Desired (top) against observed (bottom) images where chosen steps were matched."""
    import matplotlib.pyplot as plt

    reached = int(steps.max()) if len(steps) else 0
    if reached < 1:
        return
    chosen = sorted(set(np.linspace(1, reached, 5).astype(int)))
    fig, axes = plt.subplots(2, len(chosen), figsize=(3 * len(chosen), 5.5), squeeze=False,
                             constrained_layout=True)
    taught = _poses(demo.taught_poses)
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


# -- tactile-servo compare on pad experiments -----------------------------------------------------
COMPARE_KEYS = ("steps_matched", "steps_total", "failed_step", "time_to_complete_s",
                "teach_duration_s", "ncc_at_switch", "path_error_m", "max_contact_force_n")


def _cell(key: str, value) -> str:
    if value is None:
        return "-"
    if key == "ncc_at_switch":
        return f"{value['min']:.3f} / {value['median']:.3f}"
    if key == "path_error_m":
        return f"{1e3 * value['max']:.2f} / {1e3 * value['rms']:.2f}"
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def comparison_markdown(names: list[str], runs: dict[str, list[dict]], seeds: list[int],
                        sets=()) -> str:
    """One row per experiment and seed with the issue's keys, then completions per experiment."""
    header = ["experiment", "seed", "steps matched", "failed step", "time to complete [s]",
              "teach [s]", "NCC at switch min / median", "path error max / RMS [mm]",
              "max contact force [N]"]
    lines = [f"Seeds {', '.join(map(str, seeds))}." + (f" Overrides: {', '.join(sets)}."
                                                       if sets else ""), "",
             "| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for n in names:
        for seed, r in zip(seeds, runs[n]):
            matched = f"{r['steps_matched']} / {r['steps_total']}"
            cells = [n, str(seed), matched] + [_cell(k, r.get(k)) for k in COMPARE_KEYS[2:]]
            lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    for n in names:
        done = [r for r in runs[n] if r["completed"]]
        ratio = [r["time_to_complete_s"] / r["teach_duration_s"] for r in done]
        lines.append(f"- {n}: {len(done)} of {len(runs[n])} runs matched every step"
                     + (f"; time to complete / teach duration {min(ratio):.2f} .. "
                        f"{max(ratio):.2f}" if ratio else ""))
    return "\n".join(lines) + "\n"


def comparison_figures(out: Path, names: list[str], seeds: list[int], runs: dict) -> list[str]:
    """``steps.png``: the desired step over time of every run (Figs. 7b and 9b)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(names), 1, figsize=(11, 3.0 * len(names)), sharex=True,
                             constrained_layout=True, squeeze=False)
    for ax, n in zip(axes[:, 0], names):
        for seed in seeds:
            path = out / n / f"seed-{seed}" / STEPS_FILE
            if not path.is_file():
                continue
            t, step = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(0, 1), ndmin=2).T
            ax.plot(t, step, lw=0.9, label=f"seed {seed}")
        ax.axhline(runs[n][0]["steps_total"], color="0.5", ls=":", lw=0.8)
        ax.set_title(n)
        ax.set_ylabel("desired step")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8, ncol=len(seeds))
    axes[-1, 0].set_xlabel("sim time [s]")
    fig.savefig(out / "steps.png", dpi=100)
    plt.close(fig)
    return ["steps.png"]
