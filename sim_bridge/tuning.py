"""``tactile-servo tune pid``: a documented grid search of the PID baseline on training seeds.

Runs the closed loop in one process (:mod:`sim_bridge.closed_loop`, the graph's core code and
causality) for every combination of the grid on the *training* seeds (default 101-103: never
the evaluation seeds 1-5), with the experiment file's scenario (noise, pushes, duration). The
score of a combination is its worst-case (over seeds) RMS position error; a fall anywhere
disqualifies it. Ties are broken by the command's total variation. Writes every row to
``DIR/pid_search.json`` and prints the best ones.
"""
from __future__ import annotations

import itertools
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sim_bridge.closed_loop import run_pid_loop
from sim_bridge.skin_sim import SimulationConfig
from tactile_servo.core.features import FeatureConfig, VelocityFilterConfig
from tactile_servo.core.ik import IkConfig
from tactile_servo.core.metrics import compute_metrics
from tactile_servo.core.pid import PidConfig
from tactile_servo.experiment_file import load_experiment
from tactile_servo.paths import resolve_config_path

GRID = {
    "kp": [2.0, 3.0, 4.0, 6.0],  # rad/m
    "kd": [0.15, 0.3, 0.45],  # rad s/m
    "ki": [0.0, 1.0, 3.0],  # rad/(m s)
    "velocity": ["lowpass", "fir"],  # the features node's velocity filter
}


def _one(job):
    exp_path, seed, combo = job
    exp = load_experiment(exp_path)
    sim_cfg = exp.config("bottle_sim", SimulationConfig, "sim.")
    sim_cfg = replace(sim_cfg, seed=seed)
    pid = replace(exp.config("pid_controller", PidConfig, "pid."), kp=combo["kp"],
                  kd=combo["kd"], ki=combo["ki"])
    velocity = replace(exp.config("tactile_features", VelocityFilterConfig, "velocity."),
                       kind=combo["velocity"])
    start = time.perf_counter()
    trace = run_pid_loop(sim_cfg, pid, exp.duration_s,
                         features=exp.config("tactile_features", FeatureConfig, "features."),
                         velocity=velocity, ik_config=exp.config("forearm_ik", IkConfig, "ik."))
    tr = trace.arrays()
    m = compute_metrics(controller="pid", seed=seed, t=tr["t"], c_true=tr["c_true"],
                        gap=tr["gap"], t_cmd=tr["t"], alpha=tr["alpha"],
                        reference_m=pid.reference_m,
                        disturbance_times_s=sim_cfg.world.disturbance.times_s,
                        duration_s=exp.duration_s, wall_time_s=time.perf_counter() - start,
                        settling_band_m=exp.settling_band_m)
    return combo, seed, m.to_dict()


def main(args) -> int:
    args.experiment = str(resolve_config_path(args.experiment))
    seeds = [int(s) for s in args.seeds.split(",")]
    grid = dict(GRID)
    for item in args.grid or []:  # e.g. kd=0.45,0.6,0.8 (a refinement stage)
        key, _, values = item.partition("=")
        if key not in GRID:
            raise SystemExit(f"--grid {item}: key must be one of {list(GRID)}")
        grid[key] = [v if key == "velocity" else float(v) for v in values.split(",")]
    combos = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    jobs = [(args.experiment, seed, combo) for combo in combos for seed in seeds]
    rows: dict[str, dict] = {}
    with ProcessPoolExecutor(args.jobs) as pool:
        for combo, seed, metrics in tqdm(pool.map(_one, jobs), total=len(jobs), unit="run"):
            key = json.dumps(combo, sort_keys=True)
            row = rows.setdefault(key, {**combo, "runs": []})
            row["runs"].append(metrics)
    table = []
    for row in rows.values():
        runs = row["runs"]
        fell = any(r["bottle_fell"] for r in runs)
        table.append({**{k: row[k] for k in grid}, "fell": fell,
                      "worst_rms_position_error_m": max(r["rms_position_error_m"] for r in runs),
                      "mean_command_total_variation_rad":
                          float(np.mean([r["command_total_variation_rad"] for r in runs])),
                      "runs": runs})
    table.sort(key=lambda r: (r["fell"], r["worst_rms_position_error_m"]
                              if math.isfinite(r["worst_rms_position_error_m"]) else 1e9,
                              r["mean_command_total_variation_rad"]))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "pid_search.json").write_text(json.dumps({"experiment": str(args.experiment),
                                                     "training_seeds": seeds, "grid": grid,
                                                     "rows": table}, indent=1))
    print(f"{len(combos)} combinations x {len(seeds)} training seeds; best first:")
    print("| kp | kd | ki | velocity | fell | worst rms error mm | mean TV rad |")
    print("|---|---|---|---|---|---|---|")
    for r in table[: args.top]:
        print(f"| {r['kp']} | {r['kd']} | {r['ki']} | {r['velocity']} | {r['fell']} | "
              f"{1e3 * r['worst_rms_position_error_m']:.2f} | "
              f"{r['mean_command_total_variation_rad']:.2f} |")
    fallen = sum(r["fell"] for r in table)
    print(f"{fallen} of {len(table)} combinations dropped the bottle on some training seed")
    print(f"wrote {out / 'pid_search.json'}")
    return 0
