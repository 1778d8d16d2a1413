"""Read a recorded run back from its bag: series, metrics (tactile_servo.core.metrics), plots."""
from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np

from tactile_servo.bag import read_messages
from tactile_servo.core.metrics import compute_metrics
from tactile_servo.experiment_file import Experiment
from tactile_servo.ros.messages import from_time

__all__ = ["load_series", "analyse_run"]

TOPICS = ("/sim/contact_truth", "/tactile/features", "/controller/forearm_tilt",
          "/joint_commands")
STATUS_TOPIC = "/controller/ddmpc_status"


def load_series(bag: str | Path) -> dict[str, np.ndarray]:
    """The run's time series from the bag (header stamps, sim time), and under
    ``ddmpc_status`` the DDMPC node's per-solve status as dicts (with ``t``), in one pass."""
    from rclpy.serialization import deserialize_message

    classes = {}
    rows: dict[str, list] = {t: [] for t in TOPICS}
    counts: dict[str, int] = {}
    status: list[dict] = []
    for m in read_messages(bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
        if m.topic not in rows and m.topic != STATUS_TOPIC:
            continue
        if m.type not in classes:
            pkg, _, name = m.type.replace("/msg/", "/").partition("/")
            classes[m.type] = getattr(importlib.import_module(f"{pkg}.msg"), name)
        msg = deserialize_message(m.data, classes[m.type])
        t = from_time(msg.header.stamp)
        if m.topic == STATUS_TOPIC:
            values = {kv.key: kv.value for kv in msg.status[0].values}
            values["t"] = t
            status.append(values)
        elif m.topic in ("/sim/contact_truth", "/tactile/features"):
            p = msg.pose.pose.position
            extra = 1.0 if msg.child_frame_id == "contact" else 0.0
            rows[m.topic].append((t, p.x, msg.twist.twist.linear.x, p.z, extra))
        elif m.topic == "/controller/forearm_tilt":
            rows[m.topic].append((t, msg.position[0]))
        else:
            rows[m.topic].append((t, *msg.position))
    out = {"counts": counts, "ddmpc_status": status}
    for topic, data in rows.items():
        arr = np.array(sorted(data)) if data else np.zeros((0, 2))
        out[topic] = arr
    return out


def analyse_run(bag: Path, out: Path, exp: Experiment, *, seed: int, duration_s: float,
                wall_time_s: float) -> dict:
    s = load_series(bag)
    truth, tilt = s["/sim/contact_truth"], s["/controller/forearm_tilt"]
    reference = _reference(exp)
    disturbances = _disturbances(exp)
    m = compute_metrics(controller=exp.controller, seed=seed, t=truth[:, 0], c_true=truth[:, 1],
                        gap=truth[:, 3], t_cmd=tilt[:, 0], alpha=tilt[:, 1],
                        reference_m=reference, disturbance_times_s=disturbances,
                        duration_s=duration_s, wall_time_s=wall_time_s,
                        settling_band_m=exp.settling_band_m).to_dict()
    m["experiment"] = exp.name
    m["reference_m"] = reference
    m["message_counts"] = s["counts"]
    if STATUS_TOPIC in s["counts"]:
        m["ddmpc"] = ddmpc_solver_stats(s["ddmpc_status"])
    plot_run(s, out / "run.png", f"{exp.name}, seed {seed}", reference, disturbances)
    return m


def load_ddmpc_status(bag: str | Path) -> list[dict]:
    """The DDMPC node's per-solve status (controller/ddmpc_status) as dicts, with ``t``."""
    return load_series(bag)["ddmpc_status"]


def ddmpc_solver_stats(rows: list[dict]) -> dict:
    """Solves, fallbacks (by status), solves over the time budget (used or not), solve time
    percentiles, iterations, the worst slack ratio of bound (10)."""
    if not rows:
        return {"solves": 0}
    times = np.array([float(r["solve_time_ms"]) for r in rows])
    iters = np.array([int(r["iterations"]) for r in rows])
    ratio = np.array([float(r["slack_ratio"]) for r in rows])
    fallbacks: dict[str, int] = {}
    for r in rows:
        if r["ok"] != "true":
            fallbacks[r["solver_status"]] = fallbacks.get(r["solver_status"], 0) + 1
    ok = np.isfinite(ratio)
    over = sum(r["solver_status"].endswith("OVER_TIME_BUDGET") for r in rows)
    return {"solves": len(rows), "fallbacks": fallbacks, "over_time_budget": int(over),
            "solve_time_ms": {"p50": float(np.median(times)),
                              "p99": float(np.percentile(times, 99)),
                              "max": float(times.max())},
            "iterations": {"p50": float(np.median(iters)), "max": int(iters.max())},
            "max_slack_ratio": float(ratio[ok].max()) if ok.any() else None}


def _reference(exp: Experiment) -> float:
    for node in exp.nodes:
        for key, value in exp.node_params(node).items():
            if key.endswith("reference_m"):
                return float(value)
    return 0.13


def _disturbances(exp: Experiment) -> list[float]:
    return [float(t) for t in exp.node_params("bottle_sim").get(
        "sim.world.disturbance.times_s", [])]


def plot_run(s: dict, path: Path, title: str, reference: float, pushes: list[float]) -> None:
    """Fig. 7-like: position error, velocity, alpha, joint commands over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    truth, feat = s["/sim/contact_truth"], s["/tactile/features"]
    tilt, cmd = s["/controller/forearm_tilt"], s["/joint_commands"]
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True, constrained_layout=True)
    ax = axes[0]
    if len(feat):
        ax.plot(feat[:, 0], 1e3 * (feat[:, 1] - reference), "C1-", lw=0.6,
                label="measured e_c (features)")
    ax.plot(truth[:, 0], 1e3 * (truth[:, 1] - reference), "k-", lw=1.5, label="true e_c")
    ax.set_ylabel("position error [mm]")
    ax = axes[1]
    if len(feat):
        ax.plot(feat[:, 0], feat[:, 2], "C1-", lw=0.6, label="measured dc/dt")
    ax.plot(truth[:, 0], truth[:, 2], "k-", lw=1.5, label="true dc/dt")
    ax.set_ylabel("velocity [m/s]")
    ax = axes[2]
    ax.plot(tilt[:, 0], np.degrees(tilt[:, 1]), "C0-", lw=0.8, label="alpha command")
    ax.set_ylabel("alpha [deg]")
    ax = axes[3]
    names = ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow", "forearm_roll")
    for i, name in enumerate(names):
        if cmd.shape[1] > i + 1:
            ax.plot(cmd[:, 0], cmd[:, i + 1], lw=0.8, label=name)
    ax.set_ylabel("joint command [rad]")
    ax.set_xlabel("sim time [s]")
    for ax in axes:
        for t in pushes:
            ax.axvline(t, color="0.6", ls="--", lw=0.8)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_title(f"{title} (dashed: pushes)")
    fig.savefig(path, dpi=100)
    plt.close(fig)
