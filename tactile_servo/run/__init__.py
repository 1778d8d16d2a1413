"""Running an experiment file: one facade, :func:`run`, over two drivers.

* ``driver="graph"`` (:mod:`tactile_servo.run.graph`): the node graph, every node a process of
  its own as ``ros2 run`` starts it (``layout`` composes them: :data:`LAYOUTS`), recorded to a
  bag and scored from it; lockstep by default, or ``realtime``;
* ``driver="in-process"`` (:mod:`tactile_servo.run.in_process`): the same core objects and rules
  in one process, no ROS, lockstep: the same metrics, for tuning and sweeps.

Both share the run's lifecycle (:mod:`tactile_servo.run.lifecycle`: seed, duration, a collection
run first, every node's overrides). ``tactile-servo experiment`` is this module's command line.
"""
from __future__ import annotations

import argparse
import functools
import json
import sys
from pathlib import Path

from tactile_servo.run.graph import LAYOUTS, run_graph
from tactile_servo.run.in_process import run_in_process
from tactile_servo.run.lifecycle import RunPlan
from tactile_servo.run.realtime_profile import DEFAULT_PROFILE, NO_PROFILE, load_profile
from tactile_servo.spec.arguments import CPU, SECONDS, SEED, Numbers

__all__ = ["run", "DRIVERS", "LAYOUTS", "add_arguments", "add_driver_arguments",
           "add_realtime_profile_argument", "add_seeds_argument", "main"]

DRIVERS = ("graph", "in-process")


def run(experiment: str | Path, out: str | Path | None = None, *, driver: str = "graph",
        layout: str | None = None, seed: int | None = None, duration_s: float | None = None,
        sets: list[str] = (), realtime: bool = False, progress: bool = False,
        overwrite: bool = False, figures: bool = True, pin_simulator: int | None = None,
        intra_process: bool = False, realtime_profile: str = DEFAULT_PROFILE) -> dict:
    """Run an experiment file (relative: config/) and return its metrics; with ``out``, the
    run's files go there (the graph needs it: the bag). A collection run the experiment needs
    first runs with the same driver. ``figures=False`` (in process) leaves the plots and the
    series file out of ``out``: a study's thousand runs are read from their metrics.
    ``layout`` (graph): default a process per node, or with ``realtime`` the profile's;
    ``realtime_profile`` (graph, ``realtime``): the profile file (relative: config/) or
    ``"none"`` (every node at normal priority)."""
    if driver not in DRIVERS:
        raise ValueError(f"driver {driver!r}: one of {DRIVERS}")
    if not figures and driver != "in-process":
        raise ValueError("figures=False is for the in-process driver (the graph's report "
                         "draws them from the bag)")
    plan = RunPlan.of(experiment, seed, duration_s)
    again = functools.partial(run, driver=driver)  # for the collection run
    if driver == "in-process":
        if realtime:
            raise ValueError("--realtime needs the graph (--driver graph)")
        if pin_simulator is not None or intra_process:
            raise ValueError("--pin-simulator and --intra-process need the graph (--driver "
                             "graph)")
        return run_in_process(plan, out, again, sets, progress, overwrite, figures)
    if out is None:
        raise ValueError("the graph driver records a bag: give an output folder")
    profile = load_profile(realtime_profile) if realtime else None
    return run_graph(plan, out, again, sets, realtime, progress, overwrite, layout,
                     pin_simulator, intra_process, profile)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiment", help="config/experiments/NAME.yaml (relative: config/)")
    parser.add_argument("--out", required=True,
                        help="output folder (bag/, metrics.json, plots)")
    parser.add_argument("--seed", type=SEED, help="simulation seed (default: the file's)")
    parser.add_argument("--duration", type=SECONDS, help="sim seconds (default: the file's)")
    parser.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="override a node parameter (YAML value); repeatable")
    parser.add_argument("--realtime", action="store_true",
                        help="run against the wall clock, under the real-time profile")
    add_realtime_profile_argument(parser)
    add_driver_arguments(parser)
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the bag, metrics and plot of a previous run in --out")
    parser.add_argument("--pin-simulator", type=CPU, metavar="CPU",
                        help="graph driver: the simulator's process on this CPU alone, every "
                             "other process on the other CPUs")
    parser.add_argument("--intra-process", action="store_true",
                        help="layouts chain and single-process: messages between the "
                             "container's nodes (not the simulator's) handed over directly, "
                             "besides the middleware")


def add_realtime_profile_argument(parser: argparse.ArgumentParser,
                                  default: str = DEFAULT_PROFILE) -> None:
    """``--realtime-profile``, as every command that runs experiments in real time takes it."""
    shown = default if default == NO_PROFILE else f"config/{default}"
    parser.add_argument("--realtime-profile", default=default, metavar="FILE|none",
                        help=f"real time: each node's scheduling by its role, and the default "
                             f"layout (default {shown}; {NO_PROFILE}: every node at normal "
                             f"priority, by default a process per node)")


def add_driver_arguments(parser: argparse.ArgumentParser, driver_help: str = "") -> None:
    """``--driver`` and ``--layout``, as every command that runs experiments takes them."""
    parser.add_argument("--layout", choices=LAYOUTS, default=None,
                        help="graph driver: every node its own process (the default, what ros2 "
                             "run does; in real time the profile's layout), all in one process "
                             "with one executor (single-process), or the controller chain in "
                             "one process beside the simulator and the recorder (chain)")
    parser.add_argument("--driver", choices=DRIVERS, default="graph",
                        help=driver_help or "graph: every node its own process, recorded to a "
                        "bag (default); in-process: the same core objects in one process, no "
                        "ROS, no bag (the same metrics, for tuning and sweeps)")


def add_seeds_argument(parser: argparse.ArgumentParser, default: str = "1,2,3,4,5") -> None:
    """``--seeds``, as every command that runs experiments on several seeds takes it."""
    parser.add_argument("--seeds", type=Numbers(SEED), default=default,
                        help=f"comma-separated simulation seeds (default {default})")


def main(args: argparse.Namespace) -> int:
    if args.realtime and args.driver == "in-process":
        raise SystemExit("--realtime needs the graph (--driver graph)")
    try:
        metrics = run(args.experiment, args.out, driver=args.driver, layout=args.layout,
                      seed=args.seed, duration_s=args.duration, sets=args.set,
                      realtime=args.realtime, progress=True, overwrite=args.overwrite,
                      pin_simulator=args.pin_simulator, intra_process=args.intra_process,
                      realtime_profile=args.realtime_profile)
    except KeyboardInterrupt:
        print("interrupted: every node was stopped", file=sys.stderr)
        return 130
    summary = {k: v for k, v in metrics.items()
               if not isinstance(v, (dict, list)) or k == "settling_time_s"}
    print(json.dumps(summary, indent=2))
    print(f"wrote {Path(args.out) / 'metrics.json'} and plots in {args.out}")
    return 0
