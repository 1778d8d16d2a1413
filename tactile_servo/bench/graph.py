"""``tactile-servo bench graph``: the node graph's speed in lockstep and its timing in real time.

Lockstep rows: sim seconds per wall second of one experiment (default ``bottle_ddmpc``, 20 s)
run in process (no ROS) and in each graph layout (``tactile_servo.run.LAYOUTS``: every
node its own process, all in one process, the controller chain in one process).

Real-time rows: the same experiment for ``--duration`` sim seconds (default 60) against the wall
clock, in each layout, once on an idle machine and once with
every core kept busy by another process; from the simulator's ``/diagnostics`` (its loop timing,
:class:`sim_bridge.sim_node.LoopTiming`) and the bag: skin frame rate, control rate (DDMPC solves
or PID instants per second), end-to-end latency from a frame's row sample time to the arrival of
the joint command computed from it (p50, p99, max) and its graph part from the frame's
publication (``answer_*``), missed control deadlines (no command before
the next frame's physics), frames late, and whether the bottle stayed on. ``--json`` writes the
rows with named fields.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tactile_servo.analysis.recording import BagInfo, decoded_messages
from tactile_servo.ros import topics
from tactile_servo.run import LAYOUTS, run
from tactile_servo.run.processes import isolate_ros_environment

__all__ = ["sim_loop_status", "measure", "add_arguments", "main"]

FIELDS = ("layout", "executor", "load", "duration_s", "skin_rate_hz", "control_rate_hz",
          "e2e_p50_ms", "e2e_p99_ms", "e2e_max_ms", "answer_p50_ms", "answer_p99_ms",
          "missed_deadlines", "late_frames", "bottle_fell", "rms_position_error_m")


def sim_loop_status(bag: Path) -> dict[str, str]:
    """The simulator's last loop status on /diagnostics (cumulative figures)."""
    info = BagInfo()
    for _ in decoded_messages(bag, set(), info):
        pass
    return info.loop


class CpuLoad:
    """Every core busy with another process (a spinning Python loop each) while in use."""

    def __init__(self, processes: int | None = None):
        self.count = processes or os.cpu_count() or 1
        self.procs: list[subprocess.Popen] = []

    def __enter__(self):
        self.procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                      for _ in range(self.count)]
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            p.kill()
            p.wait()


def _realtime_row(experiment: str, layout: str, load: str, duration: float, out: Path) -> dict:
    def realtime_run():
        return run(experiment, out, layout=layout, duration_s=duration, realtime=True,
                   overwrite=True)

    if load == "loaded":
        with CpuLoad():
            m = realtime_run()
    else:
        m = realtime_run()
    loop = sim_loop_status(out / "bag")
    # the simulator's own first-to-last frame wall time (the runner's includes the start-up)
    wall = float(loop.get("loop_wall_s", 0.0)) or duration / m["realtime_factor"]
    counts = m["message_counts"]
    control = (counts.get(topics.absolute(topics.DDMPC_STATUS))
               or counts.get(topics.absolute(topics.TILT), 0))
    return {"layout": layout, "executor": "events", "load": load, "duration_s": duration,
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
            "late_frames": int(loop.get("late_frames", -1)),
            "bottle_fell": m["bottle_fell"], "rms_position_error_m": m["rms_position_error_m"]}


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
            layouts=LAYOUTS, loads=("idle", "loaded")) -> list[dict]:
    """Lockstep rows, then (``duration`` > 0) real-time rows per layout and load."""
    out = Path(tempfile.mkdtemp(prefix="bench_graph_"))
    rows = _lockstep_rows(experiment, lockstep_duration, out)
    for r in rows:
        print(f"lockstep  {r['layout']:>20}: {r['x_real_time']:.2f}x real time", flush=True)
    for layout in layouts if duration > 0 else ():
        for load in loads:
            r = _realtime_row(experiment, layout, load, duration, out / f"rt-{layout}-{load}")
            r["mode"] = "realtime"
            rows.append(r)
            print(f"realtime  {layout:>15} {load:>6}: skin {r['skin_rate_hz']:.1f} Hz, control "
                  f"{r['control_rate_hz']:.1f} Hz, e2e p50 {r['e2e_p50_ms']:.2f} / p99 "
                  f"{r['e2e_p99_ms']:.2f} / max {r['e2e_max_ms']:.1f} ms (answer p50 "
                  f"{r['answer_p50_ms']:.2f} / p99 {r['answer_p99_ms']:.2f} ms), missed "
                  f"{r['missed_deadlines']}, late {r['late_frames']}, fell {r['bottle_fell']}",
                  flush=True)
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", help="write the rows to this JSON file")
    parser.add_argument("--experiment", default="config/experiments/bottle_ddmpc.yaml")
    parser.add_argument("--duration", type=float, default=60.0,
                        help="sim seconds per real-time run (default 60; 0: lockstep rows "
                             "only)")
    parser.add_argument("--lockstep-duration", type=float, default=20.0,
                        help="sim seconds per lockstep run (default 20)")


def main(args: argparse.Namespace) -> int:
    isolate_ros_environment()
    rows = measure(args.experiment, args.duration, args.lockstep_duration)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
        print(f"wrote {args.json}")
    return 0
