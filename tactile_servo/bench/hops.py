"""``tactile-servo bench hops``: where a real-time frame's time goes, and what each approach buys.

Each **variant** is one way to run ``--experiment`` in real time (a layout, ``--set`` overrides,
CPU pinning); every variant runs ``--rounds`` times, the rounds interleaved (variant A, B, C, A,
B, C, ...) so that the machine's drift over the minutes falls on every variant alike. Per run,
from the simulator's final loop status in the bag:

* missed deadlines in % of frames, split by cause: the answer slower than the frame period
  (``slow``), or the next frame early because this one was published late (``early``);
* the answer latency over every answered frame, late ones included (p50, p99), and the
  simulator's lag behind its schedule when it publishes (p99);
* for ``hop-split`` (its bag recorded with ``bag_recorder.publish_times``, so each message
  carries when it was sent), the latency split (:mod:`tactile_servo.analysis.hops`): per hop
  p50, the receiving node's compute p50 and the rest (transport, wake-up, preemption);
* each node process's CPU (% of a core, from /proc).

The ``baseline`` is the experiment as shipped (a process per node, the recorder on the
EventsExecutor reading every topic). Only the ``hop-split`` variant records publish times: the
Jazzy EventsExecutor cannot pass message info, and the single-threaded executor that can costs
the recorder two to three times the CPU, so that variant measures the split of a loaded loop.
``--variants`` picks some; each runs under each of ``--loads`` (``loaded``: a CPU hog per core
at normal priority, :class:`tactile_servo.bench.graph.CpuLoad`), with the real-time profile
``--realtime-profile`` (default ``none``: every node at normal priority; a variant's own layout
either way); ``--json`` writes every row. The ``recorder-minimal`` and
``hop-split`` variants set the start-up gate of ``bottle_sim``: they are for the bottle
experiments.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import tempfile
from dataclasses import dataclass
from pathlib import Path

from tactile_servo.analysis.hops import CHAIN, hop_split
from tactile_servo.core.config import ConfigError
from tactile_servo.bench.graph import LOADS, CpuLoad, sim_loop_status
from tactile_servo.bench.soak import ProcessSampler
from tactile_servo.ros import topics
from tactile_servo.run import add_realtime_profile_argument, run
from tactile_servo.run.processes import isolate_ros_environment
from tactile_servo.spec.arguments import COUNT, SECONDS

__all__ = ["Variant", "VARIANTS", "measure", "table", "add_arguments", "main"]

# the bottle simulator's start gate without the recorder's reading its frames and joints
_SIM_READERS = (f"bottle_sim.clock.start_when_subscribed=[{topics.SKIN_FRAME}, "
                f"{topics.CONTACT_TRUTH}]")


# what the scoring needs besides the chain (the rest of the per-frame topics only the recorder
# reads, so leaving them out of the bag takes their deliveries out of the loop)
_SCORED = [topics.DIAGNOSTICS, topics.DESCRIPTION, topics.absolute(topics.CONTACT_TRUTH)]
_CHAIN = [topics.absolute(t) for t in CHAIN]
_ESSENTIAL = _CHAIN + _SCORED + [topics.absolute(topics.JOINT_STATES)]


def _records(names: list[str]) -> str:
    return f"bag_recorder.topics=[{', '.join(names)}]"


# the hop split needs publish times, which only the single-threaded executor gives the recorder
# (and costs it CPU): its own variant, recording no more than the chain and the scoring
HOP_SPLIT = "hop-split"
_HOP_TIMES = ["bag_recorder.publish_times=true", _records(_CHAIN + _SCORED), _SIM_READERS]

@dataclass(frozen=True)
class Variant:
    what: str
    layout: str = "processes"
    sets: tuple[str, ...] = ()
    pin_simulator: int | None = None
    env: tuple[tuple[str, str], ...] = ()  # environment of the node processes
    intra_process: bool = False


VARIANTS: dict[str, Variant] = {
    "baseline": Variant("a process per node, everything recorded"),
    "blas-threads": Variant("BLAS with its default threads (one per core) in every node",
                            env=(("OPENBLAS_NUM_THREADS", str(os.cpu_count() or 1)),)),
    "recorder-diet": Variant("the recorder reads the chain, the joints and what scoring needs",
                             sets=(_records(_ESSENTIAL),)),
    "recorder-minimal": Variant("the recorder reads only what scoring needs (the soak's choice)",
                                sets=(_records(_SCORED), _SIM_READERS)),
    "chain-process": Variant("features, controller and IK in one process", layout="chain"),
    "chain-intra": Variant("the same, the messages between them handed over directly",
                           layout="chain", intra_process=True),
    "single-process": Variant("every node in one process and executor",
                              layout="single-process"),
    "single-intra": Variant("the same, the chain's messages handed over directly",
                            layout="single-process", intra_process=True),
    "pinned": Variant("the simulator alone on CPU 0, the rest on CPU 1", pin_simulator=0),
    HOP_SPLIT: Variant("publish times recorded (the recorder single-threaded): the latency "
                       "split", sets=tuple(_HOP_TIMES)),
}


@contextlib.contextmanager
def _environment(values: tuple[tuple[str, str], ...]):
    """The node processes inherit these (restored afterwards)."""
    saved = {k: os.environ.get(k) for k, _ in values}
    os.environ.update(dict(values))
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _cpu_by_node(sampler: ProcessSampler) -> dict[str, float]:
    """Each node process's mean CPU over the run, % of one core."""
    rows: dict[str, list] = {}
    for t, name, pid, _, cpu in sampler.rows:
        rows.setdefault(f"{name}", []).append((t, cpu))
    out = {}
    for name, samples in rows.items():
        (t0, c0), (t1, c1) = samples[0], samples[-1]
        if t1 > t0:
            out[name] = round(100.0 * (c1 - c0) / (t1 - t0), 1)
    return out


def run_variant(experiment: str, name: str, duration: float, out: Path, load: str = "idle",
                profile: str = "none") -> dict:
    v = VARIANTS[name]
    sampler = ProcessSampler(1.0)
    sampler.start()
    try:
        with _environment(v.env), CpuLoad.of(load):
            m = run(experiment, out, layout=v.layout, duration_s=duration, realtime=True,
                    overwrite=True, sets=list(v.sets), pin_simulator=v.pin_simulator,
                    intra_process=v.intra_process, realtime_profile=profile)
    finally:
        sampler.stop()
    loop = sim_loop_status(out / "bag")
    frames = int(loop["frames"])
    row = {"variant": name, "load": load, "frames": frames, "bottle_fell": m["bottle_fell"],
           "missed_percent": 100.0 * int(loop["missed_deadlines"]) / frames,
           "missed_slow_percent": 100.0 * int(loop.get("missed_slow_answer", 0)) / frames,
           "missed_early_percent": 100.0 * int(loop.get("missed_early_next", 0)) / frames,
           "answer_p50_ms": float(loop["answer_p50_ms"]),
           "answer_p99_ms": float(loop["answer_p99_ms"]),
           "publish_lag_p99_ms": float(loop.get("publish_lag_p99_ms", "nan")),
           "cpu_percent": _cpu_by_node(sampler)}
    if name == HOP_SPLIT:
        split = hop_split(out / "bag")
        row["split"] = split.rows()
    return row


def measure(experiment: str, variants: list[str], rounds: int, duration: float,
            loads: tuple[str, ...] = ("idle",), profile: str = "none") -> list[dict]:
    out = Path(tempfile.mkdtemp(prefix="bench_hops_"))
    rows = []
    for r in range(rounds):
        for name, load in [(n, ld) for n in variants for ld in loads]:
            row = run_variant(experiment, name, duration, out / f"{name}-{load}-{r}", load,
                              profile)
            row["round"] = r
            rows.append(row)
            print(f"round {r} {name:>16} {load:>6}: missed {row['missed_percent']:5.1f} % (slow "
                  f"{row['missed_slow_percent']:.1f}, early {row['missed_early_percent']:.1f}), "
                  f"answer p50 {row['answer_p50_ms']:.2f} / p99 {row['answer_p99_ms']:.2f} ms, "
                  f"publish lag p99 {row['publish_lag_p99_ms']:.2f} ms, fell "
                  f"{row['bottle_fell']}, CPU {row['cpu_percent']}", flush=True)
            for stage in row.get("split", []):
                extra = (f", compute wall {stage['compute_p50_ms']:.3f} / CPU "
                         f"{stage['compute_cpu_p50_ms']:.3f}, rest "
                         f"{stage['transport_p50_ms']:.3f}") if "compute_p50_ms" in stage else ""
                print(f"      {stage['stage']:<58} p50 {stage['p50_ms']:6.3f} p99 "
                      f"{stage['p99_ms']:6.3f} ms{extra}")
    return rows


def table(rows: list[dict]) -> list[dict]:
    """Per variant and load, the median over its rounds (and the range of the missed share)."""
    out = []
    for name, load in dict.fromkeys((r["variant"], r["load"]) for r in rows):
        mine = [r for r in rows if r["variant"] == name and r["load"] == load]
        med = {k: statistics.median(r[k] for r in mine) for k in (
            "missed_percent", "missed_slow_percent", "missed_early_percent", "answer_p50_ms",
            "answer_p99_ms", "publish_lag_p99_ms")}
        out.append({"variant": name, "load": load, "rounds": len(mine),
                    "missed_range": (min(r["missed_percent"] for r in mine),
                                     max(r["missed_percent"] for r in mine)),
                    "falls": sum(r["bottle_fell"] is not False for r in mine),
                    "cpu_total_percent": statistics.median(
                        sum(r["cpu_percent"].values()) for r in mine), **med})
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--experiment", default="config/experiments/bottle_ddmpc.yaml")
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help=f"comma-separated, of {', '.join(VARIANTS)} (default: all)")
    parser.add_argument("--rounds", type=COUNT, default=2, help="runs per variant (default 2)")
    parser.add_argument("--duration", type=SECONDS, default=20.0,
                        help="sim seconds per run (default 20)")
    parser.add_argument("--loads", default="idle",
                        help=f"comma-separated, of {', '.join(LOADS)}: each variant runs under "
                             f"each (loaded: a CPU hog per core at normal priority; default "
                             f"idle)")
    add_realtime_profile_argument(parser, default="none")
    parser.add_argument("--json", help="write the rows and the table to this JSON file")


def main(args: argparse.Namespace) -> int:
    names = [v for v in args.variants.split(",") if v]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        raise ConfigError("--variants", args.variants, f"names of {', '.join(VARIANTS)}")
    loads = tuple(v for v in args.loads.split(",") if v)
    if not loads or any(v not in LOADS for v in loads):
        raise ConfigError("--loads", args.loads, f"names of {', '.join(LOADS)}")
    isolate_ros_environment()
    rows = measure(args.experiment, names, args.rounds, args.duration, loads,
                   args.realtime_profile)
    summary = table(rows)
    print("variant            load    rounds  missed % (median, range)  slow  early  answer p50  p99 "
          " lag p99  CPU total  falls")
    for t in summary:
        lo, hi = t["missed_range"]
        print(f"{t['variant']:<18} {t['load']:<7} {t['rounds']:>6}  {t['missed_percent']:6.1f} ({lo:.1f}-"
              f"{hi:.1f})        {t['missed_slow_percent']:5.1f} {t['missed_early_percent']:5.1f}"
              f"  {t['answer_p50_ms']:9.2f} {t['answer_p99_ms']:5.2f} "
              f"{t['publish_lag_p99_ms']:7.2f}  {t['cpu_total_percent']:8.0f}  {t['falls']:>4}")
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "table": summary}, indent=2))
        print(f"wrote {args.json}")
    return 0
