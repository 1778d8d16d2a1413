"""``tactile-servo bench skin``: skin frames per second in lockstep, no controller, no ROS.

Runs the bottle world with the default experiment configuration at the paper's skin (706 tactels)
and at the same skin area subdivided 2x2 and 4x4 (2 824 and 11 296 tactels), and reports per
configuration the frame rate, the real-time factor and the split of wall time between physics
(PyBullet steps and contact queries) and the skin model (foam, scan, read-out).
"""
from __future__ import annotations

import json
import statistics
import time
from dataclasses import asdict, dataclass

from tqdm import tqdm

from sim_bridge.skin_sim import SimulationConfig, SkinSimulation
from tactile_servo.core.skin_layout import SkinLayout, make_calibration
from tactile_servo.paths import resolve_config_path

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


def run(duration_s: float = 5.0, warmup_s: float = 0.5, seed: int = 1,
        repeats: int = 3) -> list[SkinBenchRow]:
    """One row per subdivision; each figure is the median over ``repeats`` runs (this machine's
    speed varies by tens of percent from run to run)."""
    config = SimulationConfig(seed=seed)
    config.world.disturbance.times_s = [1.0]  # a push, so the contact moves across rows
    config.world.disturbance.impulses_n_s = [0.01]
    base = SkinLayout.load(resolve_config_path(config.skin_files.layout_file))
    rows: list[SkinBenchRow] = []
    for factor in SUBDIVISIONS:
        layout = base.subdivided(factor)
        calibration = make_calibration(layout, seed)
        runs = []
        for rep in range(repeats):
            sim = SkinSimulation(config, calibration)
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


def reference_steps_per_s(steps: int = 1000, repeats: int = 5) -> float:
    """PyBullet steps per second of the shared sim notes' reference scene (a box as forearm, a
    cylinder across it, 2 degree tilt, 50 solver iterations, 1/1200 s), measured in this run: how
    fast this machine is right now. The cylinder rolls for about 1.5 s before it leaves the
    box: each repeat is a fresh scene measured over its first ``steps`` steps (median)."""
    import math

    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    from sim_bridge.arm_world import _quiet_stdout

    rates = []
    for _ in range(repeats):
        with _quiet_stdout():
            p = BulletClient(connection_mode=pybullet.DIRECT)
        p.setTimeStep(1 / 1200)
        p.setPhysicsEngineParameter(numSolverIterations=50)
        p.setGravity(0, 0, -9.81)
        tilt = p.getQuaternionFromEuler([0, math.radians(2), 0])
        box = p.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.15, 0.04, 0.02])
        p.createMultiBody(0, box, basePosition=[0, 0, 0], baseOrientation=tilt)
        cyl = p.createCollisionShape(pybullet.GEOM_CYLINDER, radius=0.035, height=0.2)
        body = p.createMultiBody(0.5, cyl, basePosition=[0, 0, 0.02 + 0.035 + 0.001],
                                 baseOrientation=p.getQuaternionFromEuler([math.pi / 2, 0, 0]))
        for b in (body, 0):
            p.changeDynamics(b, -1, lateralFriction=0.8)
        for _ in range(100):
            p.stepSimulation()
        assert p.getContactPoints(body), "reference scene: the cylinder must lie on the box"
        start = time.perf_counter()
        for _ in range(steps):
            p.stepSimulation()
        rates.append(steps / (time.perf_counter() - start))
        p.disconnect()
    return statistics.median(rates)


def main(args) -> int:
    reference = reference_steps_per_s()
    rows = run(duration_s=args.duration)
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
