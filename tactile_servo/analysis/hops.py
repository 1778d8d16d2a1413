"""The closed loop's latency, hop by hop, from a real-time bag recorded with publish times.

A bag whose recorder ran with ``publish_times`` holds, for every message, when its writer sent it
(the DDS source timestamp, one system clock for the whole machine). Every skin frame is answered
down the chain ``skin/frame -> tactile/features -> controller/forearm_tilt -> joint_commands``,
each message stamped with the contact rows' sample time, so each frame's hops can be matched:

* **scan**: the contact rows' sample time to the frame's end (sim time; real time runs 1:1);
* **hop** ``a -> b``: ``a`` sent to ``b`` sent, the receiving node's compute included; the
  node's compute alone is its own measurement (``compute.<topic>`` on its ``/diagnostics``
  state: its callback's wall time, preemption included, and its CPU time), so the hop's
  **transport, wake-up and preemption** is the hop less the CPU time (p50 against p50: an
  estimate, the two are not paired frame by frame);
* **to the simulator**: the simulator's answer latency (its loop status) minus the three hops:
  the last transport, measured over the same frames only in distribution.

Percentiles of the hops are over every answered frame of the bag; the nodes' compute and the
simulator's answer are over their last windows (the final statuses).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactile_servo.analysis.recording import BagInfo, decoded_messages
from tactile_servo.core.errors import InputError
from tactile_servo.ros import topics
from tactile_servo.ros.bag import BagMessage, stamp_ns

__all__ = ["CHAIN", "HopSplit", "hop_split"]

CHAIN = (topics.SKIN_FRAME, topics.FEATURES, topics.TILT, topics.JOINT_COMMANDS)


@dataclass
class HopSplit:
    frames: int  # frames answered down the whole chain
    scan_ms: tuple[float, float]  # (p50, p99)
    hops_ms: dict[str, tuple[float, float]]  # "a -> b": (p50, p99)
    compute_ms: dict[str, tuple[float, float]]  # receiving node's topic -> wall (p50, p99)
    compute_cpu_ms: dict[str, tuple[float, float]]  # the same in CPU time (not preempted)
    answer_ms: tuple[float, float]  # the simulator's: frame publication to command arrival

    def rows(self) -> list[dict]:
        """One row per stage: p50 and p99, and for a hop its transport (hop - compute, p50)."""
        out = [{"stage": "scan (rows sampled -> frame end)", "p50_ms": self.scan_ms[0],
                "p99_ms": self.scan_ms[1]}]
        for (a, b), (p50, p99) in zip(zip(CHAIN, CHAIN[1:]), self.hops_ms.values()):
            compute = self.compute_ms.get(a, (math.nan, math.nan))
            cpu = self.compute_cpu_ms.get(a, (math.nan, math.nan))
            out.append({"stage": f"{a} -> {b}", "p50_ms": p50, "p99_ms": p99,
                        "compute_p50_ms": compute[0], "compute_p99_ms": compute[1],
                        "compute_cpu_p50_ms": cpu[0], "transport_p50_ms": p50 - cpu[0]})
        sent = sum(p50 for p50, _ in self.hops_ms.values())
        out.append({"stage": f"{CHAIN[-1]} -> simulator (answer - hops, p50)",
                    "p50_ms": self.answer_ms[0] - sent, "p99_ms": math.nan})
        out.append({"stage": "answer (frame published -> command at the simulator)",
                    "p50_ms": self.answer_ms[0], "p99_ms": self.answer_ms[1]})
        return out


def _pcts(values) -> tuple[float, float]:
    if not len(values):
        return math.nan, math.nan
    p50, p99 = np.percentile(np.asarray(values, dtype=float), [50, 99])
    return float(p50), float(p99)


def hop_split(bag: str | Path) -> HopSplit:
    """Match every frame's chain of messages in ``bag`` and split its latency."""
    wanted = {topics.absolute(t): t for t in CHAIN}
    sent: dict[str, dict[int, int]] = {t: {} for t in CHAIN}  # topic -> stamp -> publish ns
    ends: dict[int, int] = {}  # frame stamp -> its log time (the frame's end, sim time)
    info = BagInfo()
    same_clock = False

    def collect(m: BagMessage) -> None:
        nonlocal same_clock
        topic = wanted.get(m.topic)
        if topic is None:
            return
        stamp = stamp_ns(m.data)
        sent[topic].setdefault(stamp, m.publish_time_ns)
        same_clock = same_clock or m.publish_time_ns == m.log_time_ns
        if topic == topics.SKIN_FRAME:
            ends.setdefault(stamp, m.log_time_ns)

    # the chain's raw messages by stamp; the nodes' and simulator's statuses into ``info``
    for _ in decoded_messages(bag, set(), info, raw=collect):
        pass
    if same_clock or not sent[topics.SKIN_FRAME]:
        raise InputError("publish_time", f"{bag} has none (record with "
                         "bag_recorder.publish_times: true, in real time)")
    frames = sorted(sent[topics.SKIN_FRAME])
    hops = {f"{a} -> {b}": [] for a, b in zip(CHAIN, CHAIN[1:])}
    scans = []
    answered = 0
    for stamp, features_sent in sent[topics.FEATURES].items():
        k = bisect.bisect_right(frames, stamp) - 1
        chain = [sent[topics.SKIN_FRAME].get(frames[k]) if k >= 0 else None, features_sent,
                 sent[topics.TILT].get(stamp), sent[topics.JOINT_COMMANDS].get(stamp)]
        if any(t is None for t in chain):
            continue
        answered += 1
        scans.append((ends[frames[k]] - stamp) * 1e-6)
        for key, a, b in zip(hops, chain, chain[1:]):
            hops[key].append((b - a) * 1e-6)
    compute, cpu = {}, {}
    for values in info.node_states.values():
        for t in CHAIN:
            for out, key in ((compute, f"compute.{t}"), (cpu, f"compute.{t}.cpu")):
                if f"{key}_p50_ms" in values:
                    out[t] = (float(values[f"{key}_p50_ms"]), float(values[f"{key}_p99_ms"]))
    loop = info.loop
    return HopSplit(answered, _pcts(scans), {k: _pcts(v) for k, v in hops.items()}, compute,
                    cpu,
                    (float(loop.get("answer_p50_ms", "nan")),
                     float(loop.get("answer_p99_ms", "nan"))))
