"""``tactile-servo bench graph``: the node graph's speed in lockstep and its timing in real time.

Lockstep rows: sim seconds per wall second of one experiment (default ``bottle_ddmpc``, 20 s)
run in process (no ROS) and in each graph layout (``tactile_servo.run.LAYOUTS``: every
node its own process, all in one process, the controller chain in one process).

Real-time rows: the same experiment for ``--duration`` sim seconds (default 60) against the wall
clock under the real-time profile (``--realtime-profile``), in each of ``--layouts`` (``profile``:
the profile's own, with its intra-process delivery), under each of ``--loads`` (idle, and every
core kept busy by a process at normal priority); from the simulator's ``/diagnostics`` (its loop timing,
:class:`sim_bridge.sim_node.LoopTiming`) and the bag: skin frame rate, control rate (DDMPC solves
or PID instants per second), end-to-end latency from a frame's row sample time to the arrival of
the joint command computed from it (p50, p99, max) and its graph part from the frame's
publication (``answer_*``), missed control deadlines (no command before
the next frame's physics), frames late, whether the bottle stayed on, and what the recorder
lost and how far behind it was (:func:`recorder_figures`). ``--json`` writes the
rows with named fields.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import math
import time
from pathlib import Path

import numpy as np

from tactile_servo.analysis.recording import BagInfo, decoded_messages
from tactile_servo.ros import topics
from tactile_servo.ros.bag import read_messages
from tactile_servo.core.config import ConfigError
from tactile_servo.run import LAYOUTS, add_realtime_profile_argument, run
from tactile_servo.run.realtime_profile import DEFAULT_PROFILE
from tactile_servo.run.processes import isolate_ros_environment
from tactile_servo.spec.arguments import SECONDS

__all__ = ["sim_loop_status", "recorder_figures", "CpuLoad", "LOADS", "measure", "add_arguments",
           "main"]

FIELDS = ("layout", "executor", "load", "duration_s", "skin_rate_hz", "control_rate_hz",
          "e2e_p50_ms", "e2e_p99_ms", "e2e_max_ms", "answer_p50_ms", "answer_p99_ms",
          "missed_deadlines", "late_frames", "bottle_fell", "rms_position_error_m")


def sim_loop_status(bag: Path) -> dict[str, str]:
    """The simulator's last loop status on /diagnostics (cumulative figures)."""
    info = BagInfo()
    for _ in decoded_messages(bag, set(), info):
        pass
    return info.loop


PROFILE_LAYOUT = "profile"  # --layouts: the layout the real-time profile names
LOADS = ("idle", "loaded")  # the machine as it is; a CPU hog per core beside the run


class CpuLoad:
    """Load that is not ours: every core busy with another process (a spinning Python loop
    each, at normal priority) while in use."""

    def __init__(self, processes: int | None = None):
        self.count = processes or os.cpu_count() or 1
        self.procs: list[subprocess.Popen] = []

    @classmethod
    def of(cls, load: str):
        """A context for ``load`` (one of :data:`LOADS`): the hogs, or nothing."""
        if load not in LOADS:
            raise ValueError(f"load {load!r}: one of {LOADS}")
        return cls() if load == "loaded" else contextlib.nullcontext()

    def __enter__(self):
        # each spins until its parent is gone: a bench killed without its clean-up leaves none
        spin = f"import os\nwhile os.getppid() == {os.getpid()}: pass"
        self.procs = [subprocess.Popen([sys.executable, "-c", spin]) for _ in range(self.count)]
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            p.kill()
            p.wait()


def recorder_figures(bag: Path, frames: int) -> dict[str, float]:
    """What the recorder (at normal priority) kept of the skin frames: how many it lost (the
    simulator published ``frames``) and how far behind it was, as its log time (the sim time
    of /clock when the frame came in) minus the frame's stamp (its scan's start), p50 / p99 /
    max in ms (resolution one frame: /clock advances per frame)."""
    from rclpy.serialization import deserialize_message  # the ros extra: only to read bags
    from sensor_msgs.msg import Image

    from tactile_servo.ros.codecs import from_time

    topic = topics.absolute(topics.SKIN_FRAME)
    lags = [m.log_time_ns * 1e-9 - from_time(deserialize_message(m.data, Image).header.stamp)
            for m in read_messages(bag) if m.topic == topic]
    out = {"recorder_lost_frames": frames - len(lags)}
    for name, q in (("p50", 50), ("p99", 99), ("max", 100)):
        out[f"recorder_lag_{name}_ms"] = float(np.percentile(lags, q) * 1e3) if lags else math.nan
    return out


def _realtime_row(experiment: str, layout: str, load: str, duration: float, out: Path,
                  profile: str) -> dict:
    with CpuLoad.of(load):
        m = run(experiment, out, layout=layout, duration_s=duration, realtime=True,
                overwrite=True, realtime_profile=profile)
    loop = sim_loop_status(out / "bag")
    # the simulator's own first-to-last frame wall time (the runner's includes the start-up)
    wall = float(loop.get("loop_wall_s", 0.0)) or duration / m["realtime_factor"]
    counts = m["message_counts"]
    control = (counts.get(topics.absolute(topics.DDMPC_STATUS))
               or counts.get(topics.absolute(topics.TILT), 0))
    frames = int(loop.get("frames", -1))
    return {"layout": m.get("layout", layout), "profile": profile, "executor": "events",
            "load": load, "duration_s": duration, "frames": frames,
            "skin_rate_hz": counts.get(topics.absolute(topics.SKIN_FRAME), 0) / wall,
            "control_rate_hz": control / wall,
            "e2e_p50_ms": float(loop.get("e2e_p50_ms", "nan")),
            "e2e_p99_ms": float(loop.get("e2e_p99_ms", "nan")),
            "e2e_max_ms": float(loop.get("e2e_max_ms", "nan")),
            # the graph's own part: frame publication to the answer's arrival (e2e minus the
            # scan time between the contact rows' sampling and the frame's publication)
            "answer_p50_ms": float(loop.get("answer_p50_ms", "nan")),
            "answer_p99_ms": float(loop.get("answer_p99_ms", "nan")),
            "missed_deadlines": int(loop.get("missed_deadlines", -1)),
            "missed_percent": 100.0 * int(loop.get("missed_deadlines", -1)) / max(frames, 1),
            "late_frames": int(loop.get("late_frames", -1)),
            "bottle_fell": m["bottle_fell"], "rms_position_error_m": m["rms_position_error_m"],
            **recorder_figures(out / "bag", frames)}


def _lockstep_rows(experiment: str, duration: float, out: Path) -> list[dict]:
    rows = []
    t = time.perf_counter()
    m = run(experiment, driver="in-process", duration_s=duration)
    rows.append({"mode": "lockstep", "layout": "in-process", "duration_s": duration,
                 "x_real_time": duration / (time.perf_counter() - t),
                 "loop_x_real_time": m["realtime_factor"]})
    # the containers' layouts also with intra-process delivery
    for layout, intra in [(layout, False) for layout in LAYOUTS] + [("chain", True)]:
        name = layout + ("+intra-process" if intra else "")
        m = run(experiment, out / f"lockstep-{name}", layout=layout, duration_s=duration,
                overwrite=True, intra_process=intra)
        loop = sim_loop_status(out / f"lockstep-{name}" / "bag")
        rows.append({"mode": "lockstep", "layout": name, "duration_s": duration,
                     "x_real_time": m["realtime_factor"],
                     "e2e_p50_ms": float(loop.get("e2e_p50_ms", "nan")),
                     "e2e_p99_ms": float(loop.get("e2e_p99_ms", "nan"))})
    return rows


def measure(experiment: str, duration: float, lockstep_duration: float,
            layouts=(None, *LAYOUTS), loads=LOADS, profile: str = DEFAULT_PROFILE) -> list[dict]:
    """Lockstep rows (``lockstep_duration`` > 0), then (``duration`` > 0) real-time rows per
    layout (None: the profile's) and load, under the real-time ``profile``."""
    out = Path(tempfile.mkdtemp(prefix="bench_graph_"))
    rows = _lockstep_rows(experiment, lockstep_duration, out) if lockstep_duration > 0 else []
    for r in rows:
        print(f"lockstep  {r['layout']:>20}: {r['x_real_time']:.2f}x real time", flush=True)
    for layout in layouts if duration > 0 else ():
        for load in loads:
            r = _realtime_row(experiment, layout, load, duration,
                              out / f"rt-{layout or 'profile'}-{load}", profile)
            r["mode"] = "realtime"
            rows.append(r)
            print(f"realtime  {r['layout']:>15} {load:>6}: skin {r['skin_rate_hz']:.1f} Hz, control "
                  f"{r['control_rate_hz']:.1f} Hz, e2e p50 {r['e2e_p50_ms']:.2f} / p99 "
                  f"{r['e2e_p99_ms']:.2f} / max {r['e2e_max_ms']:.1f} ms (answer p50 "
                  f"{r['answer_p50_ms']:.2f} / p99 {r['answer_p99_ms']:.2f} ms), missed "
                  f"{r['missed_deadlines']} of {r['frames']} ({r['missed_percent']:.2f} %), "
                  f"late {r['late_frames']}, fell {r['bottle_fell']}; recorder lost "
                  f"{r['recorder_lost_frames']} frames, lag p99 {r['recorder_lag_p99_ms']:.1f} / "
                  f"max {r['recorder_lag_max_ms']:.1f} ms", flush=True)
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", help="write the rows to this JSON file")
    parser.add_argument("--experiment", default="config/experiments/bottle_ddmpc.yaml")
    parser.add_argument("--duration", type=SECONDS, default=60.0,
                        help="sim seconds per real-time run (default 60; 0: lockstep rows "
                             "only)")
    parser.add_argument("--lockstep-duration", type=SECONDS, default=20.0,
                        help="sim seconds per lockstep run (default 20; 0: none)")
    parser.add_argument("--layouts", default=",".join((PROFILE_LAYOUT, *LAYOUTS)),
                        help=f"real-time rows: comma-separated, of {PROFILE_LAYOUT} (the "
                             f"profile's) and {', '.join(LAYOUTS)} (default: all)")
    parser.add_argument("--loads", default=",".join(LOADS),
                        help=f"real-time rows: comma-separated, of {', '.join(LOADS)} (loaded: "
                             f"a CPU hog per core at normal priority; default both)")
    add_realtime_profile_argument(parser)


def _names(text: str, option: str, allowed: tuple[str, ...]) -> list[str]:
    names = [v for v in text.split(",") if v]
    if not names or any(v not in allowed for v in names):
        raise ConfigError(option, text, f"comma-separated names of {', '.join(allowed)}")
    return names


def main(args: argparse.Namespace) -> int:
    layouts = [None if v == PROFILE_LAYOUT else v
               for v in _names(args.layouts, "--layouts", (PROFILE_LAYOUT, *LAYOUTS))]
    loads = _names(args.loads, "--loads", LOADS)
    isolate_ros_environment()
    rows = measure(args.experiment, args.duration, args.lockstep_duration, layouts, loads,
                   args.realtime_profile)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
        print(f"wrote {args.json}")
    return 0
