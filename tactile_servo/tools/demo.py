"""``tactile-servo demo``: the bottle world as a ROS graph, watched from another process.

Starts the ``bottle_sim`` node (its installed executable, as ``ros2 run`` would) in the bottle
experiments' world (``config/bottle_sim.yaml`` with ``config/experiments/base/bottle_250hz.yaml``:
the 250 Hz skin and its read-out calibration) with one scheduled push and no controller,
subscribes to its frames and ground truth from this process, and writes ``skin_demo.png``: a
tactile frame (in mm on the skin) beside the measured (centre of pressure, eq. 1) and true
contact position, and the tactile velocity from raw differences (eq. 2), after the features'
FIR (eq. 3, as the experiments configure it) and the truth, all of this run; and
``summary.json``.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tactile_servo.core.bottle.features import centre_of_pressure
from tactile_servo.core.bottle.velocity import VelocityEstimator, VelocityFilterConfig
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros import topics
from tactile_servo.run.processes import NodeProcess, isolate_ros_environment, wait_until
from tactile_servo.spec.arguments import SECONDS
from tactile_servo.spec.bottle_nodes import TactileFeaturesParams
from tactile_servo.spec.experiment import load_experiment

__all__ = ["add_arguments", "main"]

EXPERIMENT_BASE = "experiments/base/bottle_250hz.yaml"  # the bottle experiments' world
FILTER_FROM = "experiments/bottle_pid.yaml"  # an experiment on it (its features' filter)
PUSH_AT_S = 1.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="demo_out", help="output folder (default demo_out)")
    parser.add_argument("--duration", type=SECONDS, default=4.0,
                        help="sim seconds (default 4)")


def main(args: argparse.Namespace) -> int:
    isolate_ros_environment()
    # rclpy (the ros extra) only where it is used: the command line works without ROS
    from tactile_servo.ros.skin_listener import SkinListener

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    overrides = {"clock.duration_s": args.duration, "clock.max_realtime_factor": 2.0,
                 "clock.start_when_subscribed": [topics.SKIN_FRAME, topics.CONTACT_TRUTH],
                 "sim.world.disturbance.times_s": [PUSH_AT_S],
                 "sim.world.disturbance.impulses_n_s": [0.012]}
    with SkinListener() as listener:
        print(f"starting bottle_sim for {args.duration:g} s of sim time (log: {out}/bottle_sim.log)")
        sim = NodeProcess("bottle_sim", [resolve_config_path("bottle_sim.yaml"),
                                         resolve_config_path(EXPERIMENT_BASE)], overrides,
                          log_path=out / "bottle_sim.log")
        try:
            if not wait_until(lambda: listener.spin_once() or sim.poll() is not None,
                              timeout_s=args.duration * 20 + 30, poll_s=0.0):
                raise RuntimeError("bottle_sim did not finish in time")
            deadline = time.monotonic() + 2.0
            while time.monotonic() < deadline:  # drain what is still in flight
                listener.spin_once(0.05)
        finally:
            code = sim.stop()
        if code != 0:
            print(sim.output())
            raise SystemExit(f"bottle_sim exited with {code}")
        data = listener.arrays()
    summary = _plot(data, out / "skin_demo.png", _velocity_filter())
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))
    print(f"wrote {out / 'skin_demo.png'} and {out / 'summary.json'}")
    return 0


def _velocity_filter() -> VelocityFilterConfig:
    """The features' velocity filter as the bottle experiments configure it."""
    exp = load_experiment(resolve_config_path(FILTER_FROM))
    return exp.config("tactile_features", TactileFeaturesParams).velocity


def _pitch_m(xy: np.ndarray, rows: int) -> float:
    """The skin's tactel pitch along the forearm: the span of the tactel centres over the
    image's rows."""
    return float(np.ptp(xy[:, 0]) / max(rows - 1, 1))


def _plot(d: dict, path: Path, velocity: VelocityFilterConfig) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_frames, frames, xy = d["frame_t"], d["frames"], d["layout_xy"]
    mask = d["layout_mask"]
    cop = np.array([centre_of_pressure(f[mask], xy, threshold_n=0.02)[0][0] for f in frames])
    t_truth, c_truth, v_truth = d["truth_t"], d["truth_c"], d["truth_v"]
    period = float(np.median(np.diff(t_frames)))
    # Frame stamps are scan starts; compare with the truth half a scan later (mid-scan).
    mid = t_frames + 0.5 * period
    c_true_at = np.interp(mid, t_truth, c_truth)
    v_true_at = np.interp(mid, t_truth, v_truth)
    v_raw = np.concatenate([[np.nan], np.diff(cop) / np.diff(t_frames)])  # eq. (2)
    fir = VelocityEstimator(VelocityFilterConfig(**{**velocity.__dict__, "kind": "fir"}))
    v_fir = np.array([fir.update(t, c) if np.isfinite(c) else np.nan
                      for t, c in zip(t_frames, cop)])

    fig = plt.figure(figsize=(13, 6), constrained_layout=True)
    grid = fig.add_gridspec(2, 3, width_ratios=[1, 2, 2])
    ax_img = fig.add_subplot(grid[:, 0])
    k = int(np.argmin(np.abs(t_frames - 1.5)))
    rows, cols = frames[k].shape
    pitch_mm = 1e3 * _pitch_m(xy, rows)
    # on the skin's own coordinates: c is measured along the forearm from its elbow end
    along, across = 1e3 * xy[:, 0], 1e3 * xy[:, 1]
    img = ax_img.imshow(frames[k], origin="lower", cmap="inferno", aspect="equal",
                        extent=(across.min() - 0.5 * pitch_mm, across.max() + 0.5 * pitch_mm,
                                along.min() - 0.5 * pitch_mm, along.max() + 0.5 * pitch_mm))
    ax_img.set_title(f"tactile frame at t = {t_frames[k]:.2f} s")
    ax_img.set_xlabel("across the forearm [mm]")
    ax_img.set_ylabel("c: along the forearm, elbow -> wrist [mm]")
    fig.colorbar(img, ax=ax_img, label="force per tactel [N]", shrink=0.8)

    ax_c = fig.add_subplot(grid[0, 1:])
    ax_c.plot(t_truth, 1e3 * c_truth, "k-", lw=2, label="true c (ground truth)")
    ax_c.plot(t_frames, 1e3 * cop, "C1.", ms=2, label="measured c (centre of pressure, eq. 1)")
    ax_c.set_ylabel("contact position c [mm]")
    ax_c.legend(loc="upper left")
    ax_c.grid(alpha=0.3)
    ax_v = fig.add_subplot(grid[1, 1:], sharex=ax_c)
    ax_v.plot(t_frames, 1e3 * v_raw, color="0.75", lw=0.6,
              label="dc/dt from raw differences (eq. 2)")
    ax_v.plot(t_frames, 1e3 * v_fir, "C0", lw=1.2,
              label=f"after the features' FIR-{velocity.fir_order} (eq. 3)")
    ax_v.plot(t_truth, 1e3 * v_truth, "k-", lw=2, label="true dc/dt")
    # the raw differences swing far beyond the motion: the axis is the truth's and the FIR's
    shown = np.concatenate([np.abs(v_truth), np.abs(v_fir[np.isfinite(v_fir)])])
    lim = 1.3e3 * max(float(shown.max()), 1e-3)
    ax_v.set_ylim(-lim, lim)
    ax_v.set_xlabel("sim time [s]")
    ax_v.set_ylabel("velocity dc/dt [mm/s]")
    ax_v.legend(loc="upper left", fontsize=8)
    ax_v.grid(alpha=0.3)
    for ax in (ax_c, ax_v):
        ax.axvline(PUSH_AT_S, color="0.5", ls="--", lw=0.8)
    fig.suptitle(f"bottle_sim: the 706-tactel forearm skin at {1 / period:.0f} Hz, one push at "
                 f"t = {PUSH_AT_S:g} s (dashed), no controller")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    ok = np.isfinite(cop) & np.isfinite(v_raw)
    fir_ok = ok & np.isfinite(v_fir)
    return {
        "frames_received": int(len(frames)),
        "frame_rate_hz": round(1.0 / period, 6),
        "sim_time_s": float(t_truth[-1]) if len(t_truth) else 0.0,
        "position_error_rms_m": float(np.sqrt(np.mean((cop[ok] - c_true_at[ok]) ** 2))),
        "true_velocity_rms_m_s": float(np.sqrt(np.mean(v_true_at[ok] ** 2))),
        "raw_velocity_error_rms_m_s": float(np.sqrt(np.mean((v_raw[ok] - v_true_at[ok]) ** 2))),
        "fir_velocity_error_rms_m_s": float(np.sqrt(np.mean((v_fir[fir_ok]
                                                             - v_true_at[fir_ok]) ** 2))),
    }
