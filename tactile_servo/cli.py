"""``tactile-servo``: the project's command line, a subcommand per tool.

Every subcommand's module declares its own arguments (``add_arguments(parser)``) and runs them
(``main(args)``); the table below is all this module knows. Nothing here imports rclpy: the
commands that need ROS import it when they run.
"""
from __future__ import annotations

import argparse
import sys
import warnings
from types import ModuleType

from tactile_servo import run
from tactile_servo.analysis import ddmpc_dataset, report
from tactile_servo.bench import calibration_map as bench_calibration_map
from tactile_servo.bench import ddmpc as bench_ddmpc
from tactile_servo.bench import fuzz_bags as bench_fuzz_bags
from tactile_servo.bench import fuzz_experiments as bench_fuzz_experiments
from tactile_servo.bench import graph as bench_graph
from tactile_servo.bench import hops as bench_hops
from tactile_servo.bench import mutation as bench_mutation
from tactile_servo.bench import profile as bench_profile
from tactile_servo.bench import realtime as bench_realtime
from tactile_servo.bench import skin as bench_skin
from tactile_servo.bench import skin_noise as bench_skin_noise
from tactile_servo.bench import soak as bench_soak
from tactile_servo.bench import sweep as bench_sweep
from tactile_servo.run.user_errors import USER_ERROR_EXIT_CODE, USER_ERRORS
from tactile_servo.spec.experiment import one_line
from tactile_servo.reproduce import command as reproduce
from tactile_servo.studies import compare, regulation, sweep, tracking_range, tune
from tactile_servo.tools import (add_tf, ddmpc_law, demo, doc_numbers, fit_jacobian,
                                 launch_files, params, probe_jacobian, replay, skin_calibration)

__all__ = ["COMMANDS", "USER_ERRORS", "build_parser", "main"]

Table = dict[str, tuple["ModuleType | Table", str]]

# name -> (its module, or a table of subcommands; a one-line help)
COMMANDS: Table = {
    "experiment": (run, "run an experiment file's node graph (or in process), record, score"),
    "analyze": (report, "metrics, figures and an HTML report from a bag alone"),
    "replay": (replay, "re-run nodes of the graph on a bag's recorded inputs in lockstep; "
                       "compare their outputs with the recorded ones"),
    "add-tf": (add_tf, "copy a bag with /tf computed from its joint states (for Foxglove's "
                       "3-D panel where tf2_msgs is not installed)"),
    "reproduce": (reproduce, "does the simulation show what the papers showed: every claim's "
                             "runs, scored, in one report (report.html, claims.json)"),
    "compare": (compare, "run experiments on the same seeds or scenarios, tabulate, plot"),
    "sweep": (sweep, "an experiment over a scenario set and a parameter space, in parallel on "
                     "Dask"),
    "tune": (tune, "tune a controller on the training scenarios: the same engine, budget and "
                   "objective for both"),
    "dataset": (ddmpc_dataset, "cut a DDMPC dataset out of a collection bag"),
    "ddmpc-law": (ddmpc_law, "what a DDMPC learned from its data: its law, where it lets the "
                             "noise in, its predictor against the plant, its closed-loop modes"),
    "probe-jacobian": (probe_jacobian, "paper 001's initial Jacobian (eq. 13-20) from probe "
                                       "motions in the starting region of the pad world"),
    "regulation": (regulation, "beyond paper 001: servo to one taught image from offsets, the "
                               "convergence basins of the dynamic and the fixed Jacobian"),
    "fit-jacobian": (fit_jacobian, "paper 001's conventional fixed Jacobian: least squares "
                                   "over a whole teach run (or per window of a probe pass)"),
    "tracking-range": (tracking_range, "paper 001's Fig. 2: how far a Jacobian taken at one "
                                       "place tracks, fixed and dynamic"),
    "demo": (demo, "run the bottle world and plot a frame and the contact"),
    "params": (params, "print a node's documented default parameter file"),
    "doc-numbers": (doc_numbers, "every number in the README and docs/ that is neither "
                                 "generated, checked against the code, nor a dated record"),
    "launch-file": (launch_files, "an experiment as a ROS 2 XML launch file (the package's "
                                  "launch/ folder: --all)"),
    "skin": (skin_calibration, "skin layout tools (calibrate)"),
    "bench": ({
        "skin": (bench_skin, "skin frames per second in lockstep (no ROS)"),
        "ddmpc": (bench_ddmpc, "DDMPC time per control step: our solvers against cvxpy and "
                               "OSQP on the same problems"),
        "skin-noise": (bench_skin_noise, "how noisy the tactile velocity is on a rolling "
                                         "bottle: each read-out effect alone and all (Fig. 4)"),
        "sweep": (bench_sweep, "runs per minute of a bottle_pid sweep, 1 and 2 workers"),
        "soak": (bench_soak, "an hour in real time: each node's memory and CPU and the loop's "
                             "latency, first minutes against last"),
        "graph": (bench_graph, "the node graph: lockstep speed per layout, real-time timing "
                               "(latency, deadlines) idle and loaded"),
        "hops": (bench_hops, "where a real-time frame's time goes (scan, hops, compute) and "
                 "what each approach buys: variants run interleaved"),
        "profile": (bench_profile, "where each node process spends its time in real time "
                    "(py-spy, sampled from outside)"),
        "realtime": (bench_realtime, "experiments in real time on several seeds: falls, RMS "
                                     "error, the loop's end-to-end latency"),
        "fuzz-bags": (bench_fuzz_bags, "damaged copies of a bag analysed: refused in one line, "
                                       "or every outcome right or unknown (counts)"),
        "fuzz-experiments": (bench_fuzz_experiments, "experiment files mutated from the "
                                                     "shipped ones, run in process: ran, "
                                                     "refused in one line, tracebacks"),
        "mutation": (bench_mutation, "one-line mutants of the core modules against their "
                                     "tests: killed, survivors"),
        "calibration-map": (bench_calibration_map, "where the PID and the DDMPC keep the bottle "
                                                   "over the skin's read-out and the arm's lag, "
                                                   "and where paper 000's claims hold"),
    }, "benchmarks that print numbers"),
}


def _add(subparsers, table: Table) -> None:
    for name, (target, help_text) in table.items():
        parser = subparsers.add_parser(name, help=help_text, description=help_text)
        if isinstance(target, dict):
            _add(parser.add_subparsers(dest=name, required=True, metavar="COMMAND"), target)
        else:
            target.add_arguments(parser)
            parser.set_defaults(func=target.main)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tactile-servo", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an input error instead of its one line")
    _add(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"), COMMANDS)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    warnings.filterwarnings("ignore", module="tqdm")  # a bar's rounding is not the user's news
    try:
        return int(args.func(args) or 0)
    except USER_ERRORS as exc:
        if args.debug:
            raise
        command = args.command
        if isinstance(COMMANDS[command][0], dict):
            command += " " + getattr(args, command)
        print(f"tactile-servo {command}: error: {one_line(exc)}", file=sys.stderr)
        return USER_ERROR_EXIT_CODE


if __name__ == "__main__":
    sys.exit(main())
