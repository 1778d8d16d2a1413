"""``tactile-servo bench profile``: where each node process spends its time in real time (py-spy).

Runs ``--experiment`` in real time (a process per node) and, once sim time has started, samples
every node process with ``py-spy record`` (``pip install py-spy``; it reads the processes'
stacks from outside, so the nodes run unchanged) for ``--seconds``, all at once. Per node:
the raw profile (``<out>/<node>.txt``, collapsed stacks: ``flamegraph.pl`` or speedscope
draw it) and, printed, the functions with the largest share of the
samples, inclusive (the function and what it calls) and self (the function alone), so that the
cost of the middleware, the executor and each core object per frame can be read side by side.
``--idle`` counts samples where the process waits (off by default: the shares are of its
busy time).
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import threading
import time
from collections import Counter
from pathlib import Path

from tactile_servo.bench.soak import descendant_pids, sample_process
from tactile_servo.run import run
from tactile_servo.run.processes import isolate_ros_environment
from tactile_servo.spec.arguments import SECONDS, SECONDS_OR_ZERO

__all__ = ["stack_shares", "measure", "add_arguments", "main"]


def stack_shares(collapsed: str) -> tuple[int, Counter, Counter]:
    """From py-spy's raw (collapsed) output: total samples, and per function (``name
    (file:line)`` without the line) the samples it is on the stack (inclusive) and on top
    (self)."""
    total, inclusive, own = 0, Counter(), Counter()
    for line in collapsed.splitlines():
        stack, _, count = line.rpartition(" ")
        if not stack or not count.isdigit():
            continue
        n = int(count)
        total += n
        frames = [f.rsplit(":", 1)[0] for f in stack.split(";")]
        for f in set(frames):
            inclusive[f] += n
        own[frames[-1]] += n
    return total, inclusive, own


def _node_pids() -> dict[str, int]:
    out = {}
    for pid in descendant_pids(os.getpid()):
        s = sample_process(pid)
        if s is not None and not s[0].startswith(("py-spy", "sh")):
            out.setdefault(s[0], pid)
    return out


def measure(experiment: str, seconds: float, out: Path, idle: bool, start_s: float) -> dict:
    spy = shutil.which("py-spy")
    if spy is None:
        raise FileNotFoundError("py-spy is not installed (pip install py-spy)")
    out.mkdir(parents=True, exist_ok=True)
    result: dict = {}
    runner = threading.Thread(target=lambda: result.update(metrics=run(
        experiment, out / "run", duration_s=start_s + seconds + 5.0, realtime=True,
        overwrite=True)), daemon=True)
    runner.start()
    time.sleep(start_s)  # the graph starts, sim time begins (the runner waits for the chain)
    while runner.is_alive() and not any(n.endswith("_sim") for n in _node_pids()):
        time.sleep(0.5)
    time.sleep(2.0)
    procs = {}
    for name, pid in sorted(_node_pids().items()):
        args = [spy, "record", "--pid", str(pid), "--duration", str(int(seconds)), "--rate",
                "500", "--nonblocking", "--format", "raw", "--output", str(out / f"{name}.txt")]
        if idle:
            args.append("--idle")
        procs[name] = subprocess.Popen(args, stdout=subprocess.DEVNULL,
                                       stderr=subprocess.PIPE, text=True)
    report = {}
    for name, p in procs.items():
        _, err = p.communicate()
        path = out / f"{name}.txt"
        if p.returncode != 0 or not path.exists():
            report[name] = {"error": err.strip().splitlines()[-1:] or ["py-spy failed"]}
            continue
        total, inclusive, own = stack_shares(path.read_text())
        report[name] = {"samples": total,
                        "inclusive": [(f, n / total) for f, n in inclusive.most_common(14)],
                        "self": [(f, n / total) for f, n in own.most_common(10)]}
    runner.join()
    return report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--experiment", default="config/experiments/bottle_ddmpc.yaml")
    parser.add_argument("--seconds", type=SECONDS, default=10.0, help="seconds sampled")
    parser.add_argument("--start-s", type=SECONDS_OR_ZERO, default=8.0,
                        help="wall seconds to wait for the graph before sampling")
    parser.add_argument("--idle", action="store_true", help="count waiting samples too")
    parser.add_argument("--out", default="runs/profile", help="folder for the raw profiles")


def main(args: argparse.Namespace) -> int:
    isolate_ros_environment()
    report = measure(args.experiment, args.seconds, Path(args.out), args.idle, args.start_s)
    for name, r in report.items():
        if "error" in r:
            print(f"{name}: {r['error'][0]}")
            continue
        print(f"{name}: {r['samples']} samples")
        for label in ("inclusive", "self"):
            print(f"  {label}:")
            for f, share in r[label]:
                print(f"    {100 * share:5.1f} %  {f}")
    print(f"raw profiles in {args.out}")
    return 0
