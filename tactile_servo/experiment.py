"""``tactile-servo experiment``: run an experiment file's node graph, record it, score it.

Each node runs as its own process (the installed executables, as ``ros2 run`` starts them) with
``--params-file <experiment file>`` and the runner's overrides. In lockstep (the default) the
simulator waits, after every frame, for the joint command that answers it, so the closed loop is
the same at any machine speed; ``--realtime`` runs against the wall clock instead.

Start-up order: recorder and controller nodes first; once the runner sees the graph's edges
(features -> controller -> IK) it starts the simulator, which holds sim time at 0 until the
recorder and features subscribed and the IK publishes. The run ends when the simulator reaches
the duration; every child is stopped (SIGINT, then SIGTERM, SIGKILL), also on Ctrl-C.
Afterwards the bag is read back: ``metrics.json`` and PNG plots go to the output folder.
"""
from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path

import yaml

from tactile_servo.core.config import ConfigError
from tactile_servo.experiment_file import Experiment, load_experiment
from tactile_servo.graph import NodeProcess, isolate_ros_environment, wait_until
from tactile_servo.paths import resolve_config_path

SIM = "bottle_sim"
RECORDER = "bag_recorder"
DDMPC = "ddmpc_controller"
# graph edges the runner checks before it starts the simulator: topic -> (publishers, subscribers)
EDGES = {"tactile/features": (1, 1), "controller/forearm_tilt": (1, 1)}


def parse_sets(sets: list[str], exp: Experiment) -> dict[str, dict]:
    """``node.param=value`` (value in YAML) -> {node: {param: value}}."""
    out: dict[str, dict] = {}
    for item in sets:
        key, sep, value = item.partition("=")
        node, dot, name = key.partition(".")
        if not sep or not dot or node not in exp.nodes:
            raise ConfigError(f"--set {item}", item, f"node.param=value with node one of "
                                                     f"{exp.nodes}")
        out.setdefault(node, {})[name] = yaml.safe_load(value)
    return out


def run_experiment(path: str | Path, out: str | Path, seed: int | None = None,
                   duration_s: float | None = None, sets: list[str] = (),
                   realtime: bool = False, progress: bool = True,
                   overwrite: bool = False) -> dict:
    isolate_ros_environment()
    from tactile_servo.ros.graph_watch import GraphWatch  # rclpy after the environment is set

    path = resolve_config_path(path)
    exp = load_experiment(path)
    seed = exp.seed if seed is None else int(seed)
    duration = exp.duration_s if duration_s is None else float(duration_s)
    out = Path(out)
    sets = list(sets)
    if exp.collect:
        sets += _dataset_or_collect(exp, out, sets, progress, overwrite)
    (out / "logs").mkdir(parents=True, exist_ok=True)
    bag = out / "bag"
    if bag.exists():
        if not overwrite:
            raise FileExistsError(f"{bag} exists: choose a new --out folder or --overwrite")
        shutil.rmtree(bag)  # only what a previous run wrote here
        for name in ("metrics.json", "run.png"):
            (out / name).unlink(missing_ok=True)
    overrides = {n: {} if n == SIM else {"use_sim_time": True} for n in exp.nodes}
    overrides[SIM] = {"clock.mode": "realtime" if realtime else "lockstep",
                      "clock.wait_for_command": not realtime, "clock.duration_s": duration,
                      "sim.seed": seed,
                      "clock.start_when_subscribed": ["skin/frame:2", "sim/contact_truth",
                                                      "joint_states", "skin/layout", "/clock"]}
    if RECORDER in overrides:
        overrides[RECORDER]["output_dir"] = str(bag)
    if DDMPC in overrides:  # a wall-clock budget would make lockstep results load-dependent
        overrides[DDMPC]["controller.ddmpc.enforce_time_budget"] = realtime
    for node, params in parse_sets(list(sets), exp).items():
        overrides[node].update(params)

    procs: dict[str, NodeProcess] = {}
    wall_start = time.monotonic()
    with GraphWatch() as watch:
        try:
            for node in [n for n in exp.nodes if n != SIM]:
                procs[node] = NodeProcess(node, [path], overrides[node],
                                          log_path=out / "logs" / f"{node}.log")
            if not wait_until(lambda: watch.spin() or all(
                    watch.connected(t, *need) for t, need in EDGES.items()), 60.0, poll_s=0.0):
                _fail(procs, f"controller graph did not connect: {watch.describe(EDGES)}")
            procs[SIM] = NodeProcess(SIM, [path], overrides[SIM],
                                     log_path=out / "logs" / f"{SIM}.log")
            wall_start = time.monotonic()
            watch.follow_clock(duration, progress)
            while procs[SIM].poll() is None:
                watch.spin(0.05)
                dead = [n for n, p in procs.items() if p.poll() is not None and n != SIM]
                if dead:
                    _fail(procs, f"node(s) {dead} exited during the run")
            wall = time.monotonic() - wall_start
            sim_code = procs[SIM].wait()
        finally:
            watch.close_progress()
            codes = {n: procs[n].stop() for n in reversed(list(procs))}
    if sim_code != 0 or any(c != 0 for c in codes.values()):
        raise RuntimeError(f"nodes exited with {codes}; logs in {out / 'logs'}:\n"
                           + procs[SIM].output()[-2000:])
    from tactile_servo.analysis import analyse_run

    metrics = analyse_run(bag, out, exp, seed=seed, duration_s=duration, wall_time_s=wall)
    if exp.dataset:
        metrics["dataset"] = _cut_dataset(exp, bag, out / "dataset.npz")
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics


def _cut_dataset(exp: Experiment, bag: Path, target: Path) -> dict:
    """A collection run's dataset (experiment.dataset: sample_every, order, outputs, reference_m,
    start_s, end_s, horizon), written next to the run."""
    from tactile_servo.dataset import DatasetSpec, dataset_from_bag

    spec = dict(exp.dataset)
    horizon = int(spec.pop("horizon", 50))
    try:
        data = dataset_from_bag(bag, DatasetSpec(**spec), horizon)
    except TypeError as e:
        raise ConfigError(f"{exp.path}: experiment.dataset", exp.dataset,
                          f"keys of DatasetSpec and horizon ({e})") from e
    data.save(target)
    return {"file": str(target.resolve()), "samples": len(data.u), "rate_hz": data.rate_hz,
            "order": data.order, "eps_bar": data.eps_bar.tolist(), "source": data.source}


def _dataset_or_collect(exp: Experiment, out: Path, sets: list[str], progress: bool,
                        overwrite: bool) -> list[str]:
    """The DDMPC's dataset: the configured file if it exists, else the collection experiment
    ``experiment.collect`` is run first into ``out/collect`` and its dataset used."""
    override = [s for s in sets if s.startswith("ddmpc_controller.dataset_file=")]
    name = (override[-1].partition("=")[2] if override else
            exp.params.get("ddmpc_controller", {}).get("dataset_file", ""))
    try:
        if name and resolve_config_path(name).is_file():
            return []
    except FileNotFoundError:
        pass
    print(f"dataset {name!r} not found: running the collection experiment {exp.collect} first",
          file=sys.stderr)
    collected = run_experiment(exp.collect, out / "collect", progress=progress,
                               overwrite=overwrite)
    return [f"ddmpc_controller.dataset_file={collected['dataset']['file']}"]


def _fail(procs, message):
    raise RuntimeError(message + "\n" + "\n".join(
        f"--- {n} ---\n{p.output()[-1500:]}" for n, p in procs.items()))


def main(args) -> int:
    try:
        metrics = run_experiment(args.experiment, args.out, args.seed, args.duration, args.set,
                                 args.realtime, overwrite=args.overwrite)
    except KeyboardInterrupt:
        print("interrupted: every node was stopped", file=sys.stderr)
        return 130
    keys = ("controller", "seed", "bottle_fell", "time_on_skin_s", "rms_position_error_m",
            "max_abs_position_error_m", "command_total_variation_rad", "realtime_factor",
            "settling_time_s")
    print(json.dumps({k: metrics[k] for k in keys}, indent=2))
    print(f"wrote {Path(args.out) / 'metrics.json'}, plots and the bag in {args.out}")
    return 0


__all__ = ["run_experiment", "main"]
