"""``tactile-servo bench soak``: an experiment in real time for a long while (an hour by default),
and whether anything grows: each node process's memory and CPU, and the loop's latency.

The run is the graph of ``--experiment`` in real time for ``--minutes``, under the real-time
profile (``--realtime-profile``; its layout unless ``--layout``),
recording only ``/diagnostics``, the contact truth and the run description (an hour of skin
frames would be gigabytes; the truth says whether the bottle stayed). Meanwhile every ``--sample-s`` seconds a
thread reads each child process's resident memory and CPU time from ``/proc``. Afterwards the
simulator's loop statuses in the bag give, minute by minute, the answer latency's p99 (over its
window of the last 15 000 frames: :class:`sim_bridge.sim_node.LoopTiming`) and the deadlines
missed in that minute. Printed: the first and the last ``--compare-minutes`` (10, or a third of
a shorter run) side by side, as ratios last / first: RSS per node, CPU per node, answer p99,
missed deadlines per minute. ``--json`` writes every sample.
"""
from __future__ import annotations

import argparse
import json
import os
import threading
import time
from pathlib import Path

import numpy as np

from tactile_servo.analysis.recording import BagInfo, decoded_messages
from tactile_servo.ros import topics
from tactile_servo.run import LAYOUTS, add_realtime_profile_argument, run
from tactile_servo.run.realtime_profile import DEFAULT_PROFILE
from tactile_servo.spec.arguments import CPU, POSITIVE, SECONDS

__all__ = ["ProcessSampler", "descendant_pids", "sample_process", "loop_minutes", "measure", "add_arguments", "main"]

TICKS = os.sysconf("SC_CLK_TCK")
PAGE = os.sysconf("SC_PAGE_SIZE")


def descendant_pids(parent: int) -> list[int]:
    """Every descendant process of ``parent`` (the node processes and their children)."""
    ppid = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            ppid[int(entry.name)] = int(fields[1])
    out, frontier = [], [parent]
    while frontier:
        p = frontier.pop()
        kids = [c for c, pp in ppid.items() if pp == p]
        out += kids
        frontier += kids
    return out


def sample_process(pid: int) -> tuple[str, float, float] | None:
    """(executable name, RSS [MB], CPU time [s]) of a process, None once it is gone."""
    try:
        stat = (Path("/proc") / str(pid) / "stat").read_text()
        cmd = (Path("/proc") / str(pid) / "cmdline").read_bytes().split(b"\0")
        statm = (Path("/proc") / str(pid) / "statm").read_text().split()
    except OSError:
        return None
    fields = stat.rsplit(")", 1)[1].split()
    cpu = (int(fields[11]) + int(fields[12])) / TICKS  # utime + stime
    # a node's name: its console script (argv[1] of "python .../bottle_sim --ros-args ...")
    names = [Path(c.decode(errors="replace")).name for c in cmd[:2] if c]
    if not names:  # exiting: no command line any more
        return None
    name = next((n for n in reversed(names) if not n.startswith("python")), names[0])
    return name, int(statm[1]) * PAGE / 1e6, cpu


class ProcessSampler(threading.Thread):
    """Samples this process's children every ``period_s`` until stopped: rows of (wall s since
    start, name, pid, RSS MB, CPU s)."""

    def __init__(self, period_s: float):
        super().__init__(daemon=True)
        self.period_s = period_s
        self.rows: list[tuple[float, str, int, float, float]] = []
        self._halt = threading.Event()
        self.start_wall = time.monotonic()

    def run(self) -> None:
        while not self._halt.wait(self.period_s):
            now = time.monotonic() - self.start_wall
            for pid in descendant_pids(os.getpid()):
                s = sample_process(pid)
                if s is not None:
                    self.rows.append((now, s[0], pid, s[1], s[2]))

    def stop(self) -> None:
        self._halt.set()
        self.join()


def loop_minutes(bag: Path) -> list[dict]:
    """Per minute of sim time: the simulator's loop status at its end (answer p99 over the
    window, missed deadlines so far), and the deadlines missed within that minute."""
    statuses = []
    for topic, msg in decoded_messages(bag, {topics.absolute(topics.DIAGNOSTICS)}, BagInfo()):
        for status in msg.status:
            if status.name.endswith(topics.LOOP_SUFFIX):
                v = {kv.key: kv.value for kv in status.values}
                statuses.append((float(v["sim_time_s"]), v))
    out, missed_before, minute = [], 0, 1
    for t, v in statuses:
        if t >= 60.0 * minute:
            missed = int(v["missed_deadlines"])
            out.append({"minute": minute, "sim_time_s": t,
                        "answer_p99_ms": float(v["answer_p99_ms"]),
                        "e2e_p99_ms": float(v["e2e_p99_ms"]),
                        "missed_in_minute": missed - missed_before,
                        "frames": int(v["frames"])})
            missed_before, minute = missed, minute + 1
    return out


def _compare(values: list[tuple[float, float]], first_s: float, last_from_s: float) -> dict:
    """Mean of (t, value) over t <= first_s and over t >= last_from_s, and their ratio."""
    a = [v for t, v in values if t <= first_s]
    b = [v for t, v in values if t >= last_from_s]
    first = float(np.mean(a)) if a else float("nan")
    last = float(np.mean(b)) if b else float("nan")
    return {"first": first, "last": last, "ratio": last / first if first else float("nan")}


def measure(experiment: str, minutes: float, out: Path, sample_s: float = 10.0,
            compare_minutes: float | None = None, pin_simulator: int | None = None,
            profile: str = DEFAULT_PROFILE, layout: str | None = None) -> dict:
    compare_s = 60.0 * (compare_minutes if compare_minutes is not None
                        else min(10.0, minutes / 3.0))
    sampler = ProcessSampler(sample_s)
    sampler.start()
    try:
        metrics = run(experiment, out, duration_s=60.0 * minutes, realtime=True, overwrite=True,
                      pin_simulator=pin_simulator, realtime_profile=profile, layout=layout,
                      sets=[f"bag_recorder.topics=[{topics.DIAGNOSTICS}, "
                            f"{topics.absolute(topics.CONTACT_TRUTH)}, {topics.DESCRIPTION}]",
                            # the simulator's readers without a full recorder
                            f"bottle_sim.clock.start_when_subscribed=[{topics.SKIN_FRAME}, "
                            f"{topics.CONTACT_TRUTH}]"])
    finally:
        sampler.stop()
    wall = max((r[0] for r in sampler.rows), default=0.0)
    last_from = wall - compare_s
    report: dict = {"experiment": experiment, "minutes": minutes, "compare_s": compare_s,
                    "pin_simulator": pin_simulator, "profile": profile,
                    "layout": metrics.get("layout"),
                    "bottle_fell": metrics.get("bottle_fell"), "nodes": {}}
    by_name: dict[str, list] = {}
    for t, name, pid, rss, cpu in sampler.rows:
        by_name.setdefault(name, []).append((t, rss, cpu))
    for name, rows in sorted(by_name.items()):
        rss = [(t, r) for t, r, _ in rows]
        # CPU share between consecutive samples (one core = 100 %)
        cpu = [(t1, 100.0 * (c1 - c0) / (t1 - t0)) for (t0, _, c0), (t1, _, c1)
               in zip(rows, rows[1:]) if t1 > t0]
        report["nodes"][name] = {"rss_mb": _compare(rss, compare_s, last_from),
                                 "cpu_percent": _compare(cpu, compare_s, last_from)}
    minutes_rows = loop_minutes(out / "bag")
    sim_compare = 60.0 * max(1, round(compare_s / 60.0))
    end = 60.0 * len(minutes_rows)
    # each row at its minute's end (its status comes at or just after it: by its own sim time
    # a short soak's only minute fell outside the first window)
    report["answer_p99_ms"] = _compare([(60.0 * m["minute"], m["answer_p99_ms"])
                                        for m in minutes_rows], sim_compare, end - sim_compare)
    report["missed_per_minute"] = _compare([(60.0 * m["minute"], m["missed_in_minute"])
                                            for m in minutes_rows], sim_compare,
                                           end - sim_compare)
    report["minutes_rows"] = minutes_rows
    report["samples"] = sampler.rows
    return report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--experiment", default="config/experiments/bottle_ddmpc.yaml")
    parser.add_argument("--minutes", type=POSITIVE, default=60.0, help="real-time minutes to run")
    parser.add_argument("--sample-s", type=SECONDS, default=10.0,
                        help="seconds between process samples (default 10)")
    parser.add_argument("--compare-minutes", type=POSITIVE,
                        help="the first and last minutes compared (default 10, or a third of "
                             "a shorter run)")
    parser.add_argument("--out", default="runs/soak", help="the run's folder (its bag)")
    parser.add_argument("--json", help="write the report, every sample included")
    parser.add_argument("--pin-simulator", type=CPU, metavar="CPU",
                        help="the simulator on this CPU alone, the other nodes on the rest")
    add_realtime_profile_argument(parser)
    parser.add_argument("--layout", choices=LAYOUTS,
                        help="the graph's layout (default: the profile's)")


def main(args: argparse.Namespace) -> int:
    r = measure(args.experiment, args.minutes, Path(args.out), args.sample_s,
                args.compare_minutes, args.pin_simulator, args.realtime_profile, args.layout)
    first = r["compare_s"] / 60.0
    rows = r["minutes_rows"]  # cumulative frames; the misses per minute
    frames = rows[-1]["frames"] if rows else 0
    missed = sum(m["missed_in_minute"] for m in rows)
    print(f"soak: {r['experiment']} for {r['minutes']:g} min in real time (layout "
          f"{r['layout']}, profile {r['profile']}): missed {missed} of {frames} frames "
          f"({100.0 * missed / max(frames, 1):.2f} %); first vs last {first:g} min (last / "
          f"first); bottle fell: {r['bottle_fell']}")
    for name, v in r["nodes"].items():
        print(f"  {name:>24}: RSS {v['rss_mb']['first']:7.1f} -> {v['rss_mb']['last']:7.1f} MB "
              f"({v['rss_mb']['ratio']:.3f}), CPU {v['cpu_percent']['first']:5.1f} -> "
              f"{v['cpu_percent']['last']:5.1f} % ({v['cpu_percent']['ratio']:.3f})")
    a, m = r["answer_p99_ms"], r["missed_per_minute"]
    print(f"  answer p99 per minute: {a['first']:.2f} -> {a['last']:.2f} ms ({a['ratio']:.3f}); "
          f"missed deadlines per minute: {m['first']:.1f} -> {m['last']:.1f}")
    if args.json:
        Path(args.json).write_text(json.dumps(r, indent=2))
        print(f"wrote {args.json}")
    return 0
