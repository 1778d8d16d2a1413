"""``tactile-servo bench realtime``: experiments against the wall clock on several seeds.

Each experiment runs in real time (every node its own process, what ``ros2 run`` does) once
per seed. Per run: whether the bottle stayed on, the RMS position error, and the loop's
end-to-end latency from the simulator's ``/diagnostics`` (a frame's row sample time to the
arrival of the joint command computed from it: percentiles 1-99 and the maximum), missed
deadlines and late frames. The summary per experiment gives the median over its runs of each
latency percentile: the figures the lockstep command delay
(:class:`sim_bridge.command_delay.CommandDelayConfig`: ``delay_s`` the median, ``delay_p99_s``
the 99th percentile) is set from. ``--json`` writes the rows.
"""
from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

from tactile_servo.bench.graph import sim_loop_status
from tactile_servo.run import add_seeds_argument, run
from tactile_servo.run.processes import isolate_ros_environment
from tactile_servo.spec.arguments import SECONDS

__all__ = ["PERCENTILES", "measure", "summary", "add_arguments", "main"]

PERCENTILES = ("p01", "p10", "p25", "p50", "p75", "p90", "p99", "max")


def run_one(experiment: str, seed: int, out: Path, duration: float | None) -> dict:
    m = run(experiment, out, seed=seed, duration_s=duration, realtime=True, overwrite=True)
    loop = sim_loop_status(out / "bag")
    row = {"experiment": Path(experiment).stem, "seed": seed, "bottle_fell": m["bottle_fell"],
           "time_on_skin_s": m["time_on_skin_s"],
           "rms_position_error_m": m["rms_position_error_m"],
           "command_total_variation_common_rate_rad":
               m.get("command_total_variation_common_rate_rad", float("nan")),
           "missed_deadlines": int(loop.get("missed_deadlines", -1)),
           "late_frames": int(loop.get("late_frames", -1)),
           "frames": int(loop.get("frames", -1))}
    for p in PERCENTILES:
        row[f"e2e_{p}_ms"] = float(loop.get(f"e2e_{p}_ms", "nan"))
    return row


def summary(rows: list[dict]) -> dict[str, dict]:
    """Per experiment: runs, falls, and the median over runs of each latency percentile."""
    out: dict[str, dict] = {}
    for name in dict.fromkeys(r["experiment"] for r in rows):
        mine = [r for r in rows if r["experiment"] == name]
        out[name] = {"runs": len(mine), "falls": sum(r["bottle_fell"] is not False for r in mine)}
        for p in PERCENTILES:
            out[name][f"e2e_{p}_ms"] = statistics.median(r[f"e2e_{p}_ms"] for r in mine)
    return out


def measure(experiments: list[str], seeds: list[int],
            duration: float | None = None) -> list[dict]:
    out = Path(tempfile.mkdtemp(prefix="bench_realtime_"))
    rows = []
    for experiment in experiments:
        for seed in seeds:
            r = run_one(experiment, seed, out / f"{Path(experiment).stem}-{seed}", duration)
            rows.append(r)
            print(f"{r['experiment']:<22} seed {seed}: fell {str(r['bottle_fell']):<5} "
                  f"on skin {r['time_on_skin_s']:5.2f} s, RMS "
                  f"{1e3 * r['rms_position_error_m']:6.2f} mm, e2e p50 {r['e2e_p50_ms']:.2f} / "
                  f"p99 {r['e2e_p99_ms']:.2f} / max {r['e2e_max_ms']:.1f} ms, missed "
                  f"{r['missed_deadlines']} of {r['frames']}", flush=True)
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiments", nargs="*",
                        default=["config/experiments/bottle_pid.yaml",
                                 "config/experiments/bottle_ddmpc.yaml"])
    add_seeds_argument(parser)
    parser.add_argument("--duration", type=SECONDS, default=None,
                        help="sim seconds (default: the experiment's)")
    parser.add_argument("--json", help="write the rows and the summary to this JSON file")


def main(args: argparse.Namespace) -> int:
    isolate_ros_environment()
    rows = measure(args.experiments, args.seeds, args.duration)
    per_experiment = summary(rows)
    for name, s in per_experiment.items():
        print(f"{name}: {s['falls']}/{s['runs']} falls; e2e median over runs: "
              + ", ".join(f"{p} {s[f'e2e_{p}_ms']:.2f}" for p in PERCENTILES) + " ms")
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "summary": per_experiment},
                                              indent=2))
        print(f"wrote {args.json}")
    return 0
