"""``tactile-servo bench skin``: skin frames per second in lockstep, no controller, no ROS.

Runs the bottle world with the default experiment configuration at the paper's skin (706 tactels)
and at the same skin area subdivided 2x2 and 4x4 (2 824 and 11 296 tactels), and reports per
configuration the frame rate, the real-time factor and the split of wall time between physics
(PyBullet steps and contact queries) and the skin model (foam, scan, read-out).
"""
from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import asdict, dataclass

from tqdm import tqdm

from sim_bridge.bottle.simulation import BottleSimulation, BottleSimulationConfig
from sim_bridge.physics import reference_steps_per_s
from tactile_servo.core.skin_layout import SkinLayout, make_calibration
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.arguments import SECONDS

__all__ = ["SkinBenchRow", "measure", "add_arguments", "main"]

SUBDIVISIONS = (1, 2, 4)


@dataclass
class SkinBenchRow:
    tactels: int
    pitch_mm: float
    frames: int
    frames_per_s: float
    realtime_factor: float
    physics_ms_per_frame: float
    skin_ms_per_frame: float
    other_ms_per_frame: float
    skin_cost_ratio_vs_706: float  # skin time per frame relative to the first row
    tactel_ratio_vs_706: float


def measure(duration_s: float = 5.0, warmup_s: float = 0.5, seed: int = 1,
            repeats: int = 3) -> list[SkinBenchRow]:
    """One row per subdivision; each figure is the median over ``repeats`` runs (this machine's
    speed varies by tens of percent from run to run)."""
    config = BottleSimulationConfig(seed=seed)
    config.world.disturbance.times_s = [1.0]  # a push, so the contact moves across rows
    config.world.disturbance.impulses_n_s = [0.01]
    base = SkinLayout.load(resolve_config_path(config.skin_files.layout_file))
    rows: list[SkinBenchRow] = []
    for factor in SUBDIVISIONS:
        layout = base.subdivided(factor)
        calibration = make_calibration(layout, seed)
        runs = []
        for rep in range(repeats):
            sim = BottleSimulation(config, calibration)
            for _ in range(int(warmup_s / sim.frame_period_s)):
                sim.step_frame()
            sim.physics_time_s = sim.skin_time_s = 0.0
            frames = int(round(duration_s / sim.frame_period_s))
            start = time.perf_counter()
            for _ in tqdm(range(frames), desc=f"{layout.count:>6} tactels, run {rep + 1}/{repeats}",
                          unit="frame", leave=False):
                sim.step_frame()
            runs.append((time.perf_counter() - start, sim.physics_time_s, sim.skin_time_s))
            period = sim.frame_period_s
            sim.close()
        wall, physics, skin = (statistics.median(v) for v in zip(*runs))
        physics_ms = 1e3 * physics / frames
        skin_ms = 1e3 * skin / frames
        rows.append(SkinBenchRow(
            tactels=layout.count, pitch_mm=1e3 * layout.pitch_m, frames=frames,
            frames_per_s=frames / wall, realtime_factor=frames * period / wall,
            physics_ms_per_frame=physics_ms, skin_ms_per_frame=skin_ms,
            other_ms_per_frame=1e3 * wall / frames - physics_ms - skin_ms,
            skin_cost_ratio_vs_706=skin_ms / rows[0].skin_ms_per_frame if rows else 1.0,
            tactel_ratio_vs_706=layout.count / rows[0].tactels if rows else 1.0))
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", help="write the rows to this JSON file")
    parser.add_argument("--duration", type=SECONDS, default=5.0,
                        help="sim seconds measured per configuration (default 5)")


def main(args: argparse.Namespace) -> int:
    reference = reference_steps_per_s()
    rows = measure(duration_s=args.duration)
    header = ("tactels", "frames/s", "x real time", "physics ms", "skin ms", "other ms",
              "skin cost x", "tactels x")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print(f"| {r.tactels} | {r.frames_per_s:.0f} | {r.realtime_factor:.1f} | "
              f"{r.physics_ms_per_frame:.3f} | {r.skin_ms_per_frame:.3f} | "
              f"{r.other_ms_per_frame:.3f} | {r.skin_cost_ratio_vs_706:.2f} | "
              f"{r.tactel_ratio_vs_706:.1f} |")
    print(f"machine reference, measured in this run: {reference:.0f} PyBullet steps/s of the shared "
          f"notes' box-and-cylinder scene; the arm world's physics: "
          f"{4e3 / rows[0].physics_ms_per_frame:.0f} steps/s with its contact query")
    if args.json:
        with open(args.json, "w") as f:
            json.dump([{**asdict(r), "reference_steps_per_s": reference} for r in rows], f,
                      indent=2)
        print(f"wrote {args.json}")
    return 0
