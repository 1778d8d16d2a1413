"""``tactile-servo tune pid``: a documented grid search of the PID baseline on training seeds.

Runs the experiment in one process (:mod:`sim_bridge.in_process`: the graph's own objects and
causality, the same metrics) for every combination of the grid on the *training* seeds (default 101-103: never
the evaluation seeds 1-5), with the experiment file's scenario (noise, pushes, duration). The
score of a combination is its worst-case (over seeds) RMS position error; a fall anywhere
disqualifies it. Ties are broken by the command's total variation. Writes every row to
``DIR/pid_search.json`` and prints the best ones.
"""
from __future__ import annotations

import itertools
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sim_bridge.in_process import run_in_process
from tactile_servo.paths import resolve_config_path

GRID = {
    "kp": [2.0, 3.0, 4.0, 6.0],  # rad/m
    "kd": [0.15, 0.3, 0.45],  # rad s/m
    "ki": [0.0, 1.0, 3.0],  # rad/(m s)
    "velocity": ["lowpass", "fir"],  # the features node's velocity filter
}


def _one(job):
    exp_path, seed, combo = job
    sets = [f"pid_controller.pid.{k}={combo[k]}" for k in ("kp", "kd", "ki")]
    sets.append(f"tactile_features.velocity.kind={combo['velocity']}")
    m = run_in_process(exp_path, seed=seed, sets=sets)
    return combo, seed, m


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
