"""``tactile-servo demo``: the bottle world as a ROS graph, watched from another process.

Starts the ``bottle_sim`` node (its installed executable, as ``ros2 run`` would) with
``config/bottle_sim.yaml`` plus one scheduled push, subscribes to its frames and ground truth
from this process, and writes ``skin_demo.png``: a tactile frame beside the measured (centre of
pressure, eq. 1) and true contact position and velocity over time; then, in process, rolls the
bottle to and fro and writes ``velocity_noise.png`` (Fig. 4-like: the velocity from raw
differences, after the features' FIR, and the truth).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tactile_servo.analysis.bottle_plots import plot_velocity_noise
from tactile_servo.bench.skin_noise import configs, rolling_velocity_noise
from tactile_servo.core.bottle.features import centre_of_pressure
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros import topics
from tactile_servo.run.processes import NodeProcess, isolate_ros_environment, wait_until
from tactile_servo.spec.arguments import SECONDS

__all__ = ["add_arguments", "main"]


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
                 "sim.world.disturbance.times_s": [1.0],
                 "sim.world.disturbance.impulses_n_s": [0.012]}
    with SkinListener() as listener:
        print(f"starting bottle_sim for {args.duration:g} s of sim time (log: {out}/bottle_sim.log)")
        sim = NodeProcess("bottle_sim", [resolve_config_path("bottle_sim.yaml")], overrides,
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
    summary = _plot(data, out / "skin_demo.png")
    summary["velocity_noise"] = _velocity_noise(out / "velocity_noise.png")
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))
    print(f"wrote {out / 'skin_demo.png'}, {out / 'velocity_noise.png'}")
    return 0


def _velocity_noise(path: Path) -> dict:
    """Fig. 4-like: the tactile velocity on a rolling bottle, in process (no ROS): raw
    differences, the features' FIR and the truth (:mod:`tactile_servo.bench.skin_noise`)."""
    vn = rolling_velocity_noise(*configs())
    plot_velocity_noise(vn, path)
    return {"true_rms_m_s": vn.true_rms_m_s, "raw_error_over_signal": vn.raw_ratio,
            "fir_noise_over_signal": vn.fir_ratio}


def _plot(d: dict, path: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_frames, frames, xy = d["frame_t"], d["frames"], d["layout_xy"]
    mask = d["layout_mask"]
    cop = np.array([centre_of_pressure(f[mask], xy, threshold_n=0.02)[0][0] for f in frames])
    t_truth, c_truth, v_truth = d["truth_t"], d["truth_c"], d["truth_v"]
    # Frame stamps are scan starts; compare with the truth half a scan later (mid-scan).
    mid = t_frames + 0.5 / 300.0
    c_true_at = np.interp(mid, t_truth, c_truth)
    v_true_at = np.interp(mid, t_truth, v_truth)
    v_raw = np.concatenate([[np.nan], np.diff(cop) / np.diff(t_frames)])  # eq. (2)

    fig = plt.figure(figsize=(13, 6), constrained_layout=True)
    grid = fig.add_gridspec(2, 3, width_ratios=[1, 2, 2])
    ax_img = fig.add_subplot(grid[:, 0])
    k = int(np.argmin(np.abs(t_frames - 1.5)))
    img = ax_img.imshow(frames[k], origin="lower", cmap="inferno", aspect="equal",
                        extent=(-0.5, frames[k].shape[1] - 0.5, -0.5, frames[k].shape[0] - 0.5))
    ax_img.set_title(f"tactile frame at t = {t_frames[k]:.2f} s")
    ax_img.set_xlabel("column (across forearm)")
    ax_img.set_ylabel("row (elbow -> wrist)")
    fig.colorbar(img, ax=ax_img, label="force per tactel [N]", shrink=0.8)

    ax_c = fig.add_subplot(grid[0, 1:])
    ax_c.plot(t_truth, 1e3 * c_truth, "k-", lw=2, label="true c (ground truth)")
    ax_c.plot(t_frames, 1e3 * cop, "C1.", ms=2, label="measured c (centre of pressure, eq. 1)")
    ax_c.set_ylabel("contact position c [mm]")
    ax_c.legend(loc="upper left")
    ax_c.grid(alpha=0.3)
    ax_v = fig.add_subplot(grid[1, 1:], sharex=ax_c)
    ax_v.plot(t_frames, v_raw, "C1-", lw=0.6, label="dc/dt from raw differences (eq. 2)")
    ax_v.plot(t_truth, v_truth, "k-", lw=2, label="true dc/dt")
    ax_v.set_xlabel("sim time [s]")
    ax_v.set_ylabel("velocity [m/s]")
    ax_v.legend(loc="upper left")
    ax_v.grid(alpha=0.3)
    fig.suptitle("bottle_sim: 706-tactel forearm skin, one push at t = 1 s (no controller)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    ok = np.isfinite(cop) & np.isfinite(v_raw)
    return {
        "frames_received": int(len(frames)),
        "sim_time_s": float(t_truth[-1]) if len(t_truth) else 0.0,
        "position_error_rms_m": float(np.sqrt(np.mean((cop[ok] - c_true_at[ok]) ** 2))),
        "raw_velocity_error_rms_m_s": float(np.sqrt(np.mean((v_raw[ok] - v_true_at[ok]) ** 2))),
        "true_velocity_rms_m_s": float(np.sqrt(np.mean(v_truth ** 2))),
    }
