"""Paper 001's Fig. 2 as the paper draws it: how far a fixed Jacobian tracks the taught sequence,
against where along the path it was taken, beside the dynamic estimate. No ROS.

``tactile-servo tracking-range`` takes a path Jacobian (``tactile-servo fit-jacobian
--window-m``: one Jacobian per window of a probe pass along the object) and, at each of a row of
places along the path, starts the servo on the taught pose of the step there, following the
demonstration from that step on, with that place's Jacobian

* held fixed (``update_jacobian: false``): the conventional tactile Jacobian, right where it was
  taken, and
* as the initial estimate of the online update (eq. 11-12): the dynamic one.

Everything else is the experiment's servo (the travel gate and the pull; the recovery and the
scan off: the range is the Jacobian's). The range tracked is the taught distance along y from
the start step to the last step matched.
"""
from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tactile_servo.analysis.pad import demonstration_path
from tactile_servo.core.pad.jacobian_servo import Demonstration
from tactile_servo.core.pad.path_jacobian import PathJacobian
from tactile_servo.core.pad.tactile_jacobian import JacobianFile
from tactile_servo.paths import resolve_config_path
from tactile_servo.run.in_process import run_pad_loop
from tactile_servo.spec.experiment import load_experiment, parse_sets
from tactile_servo.studies.tracking_range_plots import plot_tracking_range
from tactile_servo.spec.arguments import WORKERS

__all__ = ["TrackingRangeSpec", "tracking_run", "tracking_range_study", "add_arguments", "main"]

SERVO = "jacobian_servo.servo."
JACOBIAN_ALONE = [f"{SERVO}sequencer.recovery_steps=0", f"{SERVO}search.range_m=0"]


@dataclass
class TrackingRangeSpec:
    experiment: str = "experiments/jacobian_object1.yaml"
    path_jacobian: str = "jacobians/path_object1.npz"
    places_m: list[float] = field(default_factory=lambda: [0.01 * k for k in range(15)])
    speed_m_s: float = 0.01  # the teach speed: the run lasts the rest of the path at it,
    slack: float = 1.5  # times this, plus
    extra_s: float = 2.0
    seed: int = 1


def tracking_run(experiment: str, demo_file: str, jacobian_file: str, start_q: list[float],
                 update: bool, seed: int, duration_s: float) -> int:
    """One run from a place: the steps matched."""
    exp = load_experiment(resolve_config_path(experiment))
    sets = JACOBIAN_ALONE + [
        f"jacobian_servo.demonstration_file={demo_file}",
        f"jacobian_servo.jacobian_file={jacobian_file}", "jacobian_servo.path_jacobian_file=''",
        f"{SERVO}update_jacobian={'true' if update else 'false'}",
        f"pad_sim.sim.world.initial_pose=[{', '.join(f'{v:.9g}' for v in start_q)}]",
        f"pad_sim.sim.seed={seed}"]
    s, _ = run_pad_loop(exp, parse_sets(sets, exp), duration_s)
    return max((int(r["step"]) for r in s.status), default=0)


def tracking_range_study(spec: TrackingRangeSpec, out: str | Path, workers: int = 2) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    exp = load_experiment(resolve_config_path(spec.experiment))
    demo = Demonstration.load(resolve_config_path(demonstration_path(exp, {})))
    path = PathJacobian.load(resolve_config_path(spec.path_jacobian))
    along = demo.taught_poses[:, 0] - demo.taught_poses[0, 0]
    tasks, keys = [], []
    for place in spec.places_m:
        step = int(np.searchsorted(along, place))
        if step >= demo.steps - 10:
            continue
        demo_file = out / f"from-step-{step}.npz"
        Demonstration(demo.images[step:], demo.rate_hz, f"{demo.source}, from step {step}",
                      demo.taught_poses[step:]).save(demo_file)
        jac_file = out / f"window-{step}.npz"
        JacobianFile(path.at(float(along[step])), "all", f"{path.source}: the window at "
                     f"{along[step] * 1e3:.1f} mm").save(jac_file)
        rest = float(along[-1] - along[step])
        duration = rest / spec.speed_m_s * spec.slack + spec.extra_s
        for update in (False, True):
            keys.append(dict(place_m=float(along[step]), step=step, update=update,
                             rest_m=rest))
            tasks.append((spec.experiment, str(demo_file), str(jac_file),
                          demo.taught_poses[step].tolist(), update, spec.seed, duration))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(tracking_run, *t) for t in tasks]
        matched = [f.result() for f in tqdm(futures, desc="tracking range", unit="run")]
    rows = []
    for key, m in zip(keys, matched):
        last = min(key["step"] + max(m, 1) - 1, demo.steps - 1)
        tracked = float(along[last] - along[key["step"]]) if m > 0 else 0.0
        rows.append({**key, "steps_matched": m, "tracked_m": tracked,
                     "to_the_end": m >= demo.steps - key["step"]})
    summary = {}
    for update, name in ((False, "fixed"), (True, "dynamic")):
        mine = [r for r in rows if r["update"] == update]
        tracked = np.array([r["tracked_m"] for r in mine])
        summary[name] = (f"median {np.median(tracked) * 1e3:.1f} mm tracked, to the end from "
                         f"{sum(r['to_the_end'] for r in mine)} of {len(mine)} places")
    result = {"spec": asdict(spec), "summary": summary, "rows": rows}
    (out / "tracking_range.json").write_text(json.dumps(result, indent=2))
    plot_tracking_range(rows, exp.name, out / "tracking_range.png")
    return result


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--experiment", default="experiments/jacobian_object1.yaml")
    parser.add_argument("--path-jacobian", default="jacobians/path_object1.npz",
                        help="the per-window Jacobians (tactile-servo fit-jacobian --window-m)")
    parser.add_argument("--places-mm", default="0,10,20,30,40,50,60,70,80,90,100,110,120,130,140",
                        help="comma-separated places along the path [mm]")
    parser.add_argument("--workers", type=WORKERS, default=2)
    parser.add_argument("--out", required=True, help="DIR for tracking_range.json and .png")


def main(args: argparse.Namespace) -> int:
    spec = TrackingRangeSpec(experiment=args.experiment, path_jacobian=args.path_jacobian,
                             places_m=[float(p) * 1e-3 for p in args.places_mm.split(",")
                                       if p.strip()])
    result = tracking_range_study(spec, args.out, args.workers)
    for k, v in result["summary"].items():
        print(f"{k}: {v}")
    print(f"wrote {args.out}/tracking_range.json and tracking_range.png")
    return 0
