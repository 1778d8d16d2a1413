"""Beyond paper 001: regulation, the classic tactile servo task. No ROS.

``tactile-servo regulation`` holds one taught image as the desired one (a demonstration of that
single step, never counted as matched: the NCC threshold is 1) and starts the pad at offsets from
the step's taught pose, on a grid over y and z and over y and roll; after ``duration_s`` the pad
has converged when its mean pose over the last ``settle_window_s`` is within the tolerances of
the taught pose. Each grid point runs with the dynamic Jacobian (the update on) and with the
start region's probe Jacobian held fixed, both from the same initial estimate, through the
in-process loop of the experiment given (its servo gains and pad; the travel gate and the pull
are off: there is no path; so is the scan for the start: the basin is the image law's). The
result is each Jacobian's convergence basin
(:mod:`tactile_servo.studies.regulation_plots` draws it).
"""
from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tactile_servo.analysis.pad import demonstration_path, poses
from tactile_servo.core.pad.jacobian_servo import Demonstration
from tactile_servo.paths import resolve_config_path
from tactile_servo.run.in_process import run_pad_loop
from tactile_servo.spec.experiment import load_experiment, parse_sets
from tactile_servo.studies.regulation_plots import plot_basins
from tactile_servo.spec.arguments import WORKERS

__all__ = ["RegulationSpec", "regulation_run", "regulation_study", "add_arguments", "main"]

SERVO = "jacobian_servo.servo."
NO_PATH = [f"{SERVO}sequencer.travel_window_m=0", f"{SERVO}sequencer.first_step_ncc=0",
           f"{SERVO}pi.travel_gain=0", f"{SERVO}sequencer.ncc_threshold=1",
           f"{SERVO}sequencer.step_timeout_s=3600", f"{SERVO}search.range_m=0"]


@dataclass
class RegulationSpec:
    experiment: str = "experiments/jacobian_object1.yaml"
    steps: list[int] = field(default_factory=lambda: [0, 800])  # the taught images to reach
    y_offsets_m: list[float] = field(default_factory=lambda: list(np.linspace(-0.006, 0.006, 9)))
    z_offsets_m: list[float] = field(default_factory=lambda: list(np.linspace(-0.0006, 0.0006,
                                                                               5)))
    roll_offsets_rad: list[float] = field(default_factory=lambda: list(np.linspace(-0.04, 0.04,
                                                                                    5)))
    duration_s: float = 4.0
    settle_window_s: float = 0.5
    tolerance: tuple[float, float, float] = (0.0005, 0.0003, 0.005)  # y, z [m], roll [rad]
    seed: int = 1


def _one_step_demo(source: Path, step: int, out: Path) -> tuple[Path, np.ndarray]:
    demo = Demonstration.load(source)
    if not 0 <= step < demo.steps:
        raise ValueError(f"step {step} is not within the demonstration's {demo.steps} steps")
    path = out / f"step-{step}.npz"
    Demonstration(demo.images[step:step + 1], demo.rate_hz, f"{demo.source}, step {step}",
                  demo.taught_poses[step:step + 1]).save(path)
    return path, demo.taught_poses[step]


def regulation_run(experiment: str, demo_file: str, start_q: list[float], update: bool,
                   seed: int, duration_s: float, window_s: float) -> list[float]:
    """One run: the face's mean pose over the last ``window_s`` (y, z, roll)."""
    exp = load_experiment(resolve_config_path(experiment))
    sets = NO_PATH + [f"jacobian_servo.demonstration_file={demo_file}",
                      f"{SERVO}update_jacobian={'true' if update else 'false'}",
                      f"pad_sim.sim.world.initial_pose=[{', '.join(f'{v:.9g}' for v in start_q)}]",
                      f"pad_sim.sim.seed={seed}"]
    s, _ = run_pad_loop(exp, parse_sets(sets, exp), duration_s)
    last = s.t_joints >= s.end_s - window_s
    return poses(s.q[last]).mean(axis=0).tolist()


def regulation_study(spec: RegulationSpec, out: str | Path, workers: int = 2) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    exp = load_experiment(resolve_config_path(spec.experiment))
    source = resolve_config_path(demonstration_path(exp, {}))
    tasks, keys = [], []
    for step in spec.steps:
        demo_file, q0 = _one_step_demo(source, step, out)
        target = poses(np.asarray([q0]))[0]
        for plane, second in (("z", spec.z_offsets_m), ("roll", spec.roll_offsets_rad)):
            for dy in spec.y_offsets_m:
                for d2 in second:
                    q = np.array(q0, dtype=float)
                    q[0] += dy
                    q[1 if plane == "z" else 2] += d2
                    for update in (True, False):
                        keys.append(dict(step=step, plane=plane, dy=float(dy), d2=float(d2),
                                         update=update, target=target.tolist()))
                        tasks.append((spec.experiment, str(demo_file), q.tolist(), update,
                                      spec.seed, spec.duration_s, spec.settle_window_s))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(regulation_run, *t) for t in tasks]
        finals = [f.result() for f in tqdm(futures, desc="regulation", unit="run")]
    tol = np.asarray(spec.tolerance)
    rows = []
    for key, final in zip(keys, finals):
        error = np.asarray(final) - np.asarray(key["target"])
        rows.append({**key, "final": final, "error": error.tolist(),
                     "converged": bool(np.all(np.abs(error) <= tol))})
    summary = {}
    for step in spec.steps:
        for plane in ("z", "roll"):
            for update in (True, False):
                mine = [r for r in rows if r["step"] == step and r["plane"] == plane and
                        r["update"] == update]
                summary[f"step {step}, y-{plane}, {'dynamic' if update else 'fixed'}"] = \
                    f"{sum(r['converged'] for r in mine)} of {len(mine)}"
    result = {"spec": asdict(spec), "summary": summary, "rows": rows}
    (out / "regulation.json").write_text(json.dumps(result, indent=2))
    plot_basins(rows, spec, out / "basins.png")
    return result


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--experiment", default="experiments/jacobian_object1.yaml")
    parser.add_argument("--steps", default="0,800",
                        help="comma-separated taught steps to reach (default 0,800)")
    parser.add_argument("--workers", type=WORKERS, default=2)
    parser.add_argument("--out", required=True, help="DIR for regulation.json and basins.png")


def main(args: argparse.Namespace) -> int:
    spec = RegulationSpec(experiment=args.experiment,
                          steps=[int(s) for s in args.steps.split(",") if s.strip()])
    result = regulation_study(spec, args.out, args.workers)
    for k, v in result["summary"].items():
        print(f"{k}: converged {v}")
    print(f"wrote {args.out}/regulation.json and basins.png")
    return 0
