"""``tactile-servo bench fuzz-bags BAG --cases N``: does ``analyze`` claim only what a damaged
bag shows? Prints the counts.

Each case is the recorded bag ``BAG`` (a run's rosbag2 folder) made worse one way
(:data:`MUTATIONS`): cut at a random byte; a few bytes flipped anywhere; its chunks put in
another order; header stamps of some messages moved out of order or duplicated. The case is
analysed as ``tactile-servo analyze`` does (:func:`tactile_servo.analysis.report.analyze_bag`,
its figures and report page included unless ``--no-report``) and judged against the untouched bag's analysis (:func:`false_outcomes`):

* **refused**: a user error (exit 2 at the command line) whose message is one line;
* **honest**: metrics whose every outcome (a fall, a completion, whether each push settled) is
  the untouched run's or unknown (None, with its reason), and whose time on the skin is within
  what the bag covers;
* **false**: an outcome that differs from the untouched run's; **traceback**: any other error.

The target is no false outcome and no traceback. No ROS at import (reading bags needs the
``ros`` extra's rclpy).
"""
from __future__ import annotations

import argparse
import io
import json
import shutil
import struct
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from tqdm import tqdm

from tactile_servo.analysis.coverage import UNKNOWN
from tactile_servo.analysis.report import EDGE_TOLERANCE_S, analyze_bag
from tactile_servo.ros.bag import (MCAP_NAME, BagWriter, bag_topics, leading_stamp,
                                   read_messages)
from tactile_servo.run.user_errors import USER_ERRORS
from tactile_servo.spec.arguments import COUNT, SEED

__all__ = ["MUTATIONS", "FuzzCounts", "mutate", "false_outcomes", "fuzz_bags", "add_arguments",
           "main"]

MUTATIONS = ("truncate", "flip", "reorder_chunks", "stamps")
FALL_KEYS = ("bottle_fell", "fell")


@dataclass
class FuzzCounts:
    cases: int = 0
    refused: int = 0
    honest: int = 0
    false: int = 0
    tracebacks: int = 0
    per_mutation: dict[str, dict[str, int]] = field(default_factory=dict)
    examples: list[str] = field(default_factory=list)  # the first false or traceback cases

    def add(self, mutation: str, verdict: str, detail: str = "") -> None:
        self.cases += 1
        setattr(self, verdict, getattr(self, verdict) + 1)
        row = self.per_mutation.setdefault(mutation, {"refused": 0, "honest": 0, "false": 0,
                                                      "tracebacks": 0})
        row[verdict] += 1
        if verdict in ("false", "tracebacks") and len(self.examples) < 10:
            self.examples.append(f"{mutation}: {detail}")


def _chunk_spans(data: bytes) -> list[tuple[int, int]]:
    """(start, end) of each chunk with the records after it up to the next chunk."""
    summary = make_reader(io.BytesIO(data)).get_summary()
    starts = sorted(c.chunk_start_offset for c in summary.chunk_indexes)
    data_end = max(c.chunk_start_offset + c.chunk_length for c in summary.chunk_indexes)
    ends = starts[1:] + [data_end]
    return list(zip(starts, ends))


def _stamped(folder: Path, rng: np.random.Generator, out: Path) -> None:
    """The bag rewritten with some messages' header stamps moved out of order or duplicated."""
    writer = BagWriter(out, flush_period_s=1e9)
    for topic, info in bag_topics(folder).items():
        writer.add_topic(topic, info.type, info.qos)
    previous: dict[str, bytes] = {}
    for m in read_messages(folder):
        data = m.data
        if leading_stamp(m.type) and len(data) >= 12:
            stamp = data[4:12]
            roll = rng.random()
            if roll < 0.02 and m.topic in previous:  # the previous message's stamp again
                data = data[:4] + previous[m.topic] + data[12:]
            elif roll < 0.04:  # a stamp up to 0.5 s off, either way
                sec, nsec = struct.unpack("<iI", stamp)
                t = max(sec + nsec * 1e-9 + rng.uniform(-0.5, 0.5), 0.0)
                data = data[:4] + struct.pack("<iI", int(t), int((t % 1.0) * 1e9)) + data[12:]
            previous[m.topic] = stamp
        writer.write(m.topic, data, m.log_time_ns, m.publish_time_ns)
    writer.close()


def mutate(folder: Path, kind: str, rng: np.random.Generator, out: Path) -> None:
    """Write the bag ``folder`` made worse by mutation ``kind`` into ``out`` (a new folder)."""
    data = (folder / MCAP_NAME).read_bytes()
    if kind == "stamps":
        _stamped(folder, rng, out)
        return
    out.mkdir(parents=True)
    if (folder / "metadata.yaml").is_file():
        shutil.copyfile(folder / "metadata.yaml", out / "metadata.yaml")
    if kind == "truncate":
        data = data[:int(rng.integers(0, len(data)))]
    elif kind == "flip":
        buf = bytearray(data)
        for at in rng.integers(0, len(buf), size=int(rng.integers(1, 9))):
            buf[at] ^= int(rng.integers(1, 256))
        data = bytes(buf)
    elif kind == "reorder_chunks":
        spans = _chunk_spans(data)
        order = rng.permutation(len(spans))
        body = b"".join(data[spans[k][0]:spans[k][1]] for k in order)
        data = data[:spans[0][0]] + body + data[spans[-1][1]:]
    else:
        raise ValueError(f"mutation {kind!r}: one of {MUTATIONS}")
    (out / MCAP_NAME).write_bytes(data)


def false_outcomes(truth: dict, got: dict) -> list[str]:
    """Every outcome of ``got`` (a damaged bag's metrics) that the untouched run's ``truth``
    contradicts; unknown outcomes (None) are never false."""
    wrong = []
    unknown = got.get(UNKNOWN) or {}
    for key in FALL_KEYS + ("completed",):
        if key in truth and got.get(key) is not None and got[key] != truth[key]:
            wrong.append(f"{key} {got[key]} (the run: {truth[key]})")
    covered = got.get("bag_ends_s", got.get("duration_s", 0.0))
    if "time_on_skin_s" in got and got["time_on_skin_s"] > covered + EDGE_TOLERANCE_S:
        wrong.append(f"time_on_skin_s {got['time_on_skin_s']} past the bag's end {covered}")
    for i, (g, t) in enumerate(zip(got.get("settling_time_s") or [],
                                   truth.get("settling_time_s") or [])):
        if f"settling_time_s[{i}]" in unknown:
            continue
        if (g is None) != (t is None):
            wrong.append(f"push {i} {'never settled' if g is None else 'settled'} (the run: "
                         f"{'never settled' if t is None else 'settled'})")
    return wrong


def _one_line(exc: BaseException) -> bool:
    return "\n" not in str(exc).strip()


def fuzz_bags(bag: str | Path, cases: int, seed: int = 0, progress: bool = True,
              mutations: tuple[str, ...] = MUTATIONS, report: bool = True) -> FuzzCounts:
    """``cases`` damaged copies of ``bag`` analysed and judged (module docstring); with
    ``report``, each as ``tactile-servo analyze`` does it, its figures and page included."""
    bag = Path(bag)
    truth = analyze_bag(bag, None)
    rng = np.random.default_rng(seed)
    counts = FuzzCounts()
    with tempfile.TemporaryDirectory() as tmp:
        for k in tqdm(range(cases), unit="bag", desc="fuzz-bags", disable=not progress):
            kind = mutations[k % len(mutations)]
            case = Path(tmp) / f"case-{k}"
            mutate(bag, kind, rng, case)
            try:
                got = analyze_bag(case, case / "report" if report else None)
            except USER_ERRORS as exc:
                if _one_line(exc):
                    counts.add(kind, "refused")
                else:
                    counts.add(kind, "tracebacks", f"case {k}: a message of several lines")
            except Exception as exc:  # noqa: BLE001 - what the fuzz is looking for
                counts.add(kind, "tracebacks", f"case {k}: {type(exc).__name__}: {exc}")
            else:
                wrong = false_outcomes(truth, got)
                counts.add(kind, "false" if wrong else "honest", f"case {k}: {'; '.join(wrong)}")
            shutil.rmtree(case, ignore_errors=True)
    return counts


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="a run's rosbag2 folder (the runner's DIR/bag)")
    parser.add_argument("--cases", type=COUNT, default=500, help="damaged copies (default 500)")
    parser.add_argument("--seed", type=SEED, default=0, help="the mutations' seed")
    parser.add_argument("--json", help="write the counts to this JSON file")
    parser.add_argument("--no-report", action="store_true",
                        help="metrics only: no figures or report page per case (faster)")


def main(args: argparse.Namespace) -> int:
    counts = fuzz_bags(args.bag, args.cases, args.seed, report=not args.no_report)
    print(f"{counts.cases} damaged bags: {counts.refused} refused in one line, "
          f"{counts.honest} honest, {counts.false} false outcomes, {counts.tracebacks} "
          f"tracebacks")
    for kind, row in counts.per_mutation.items():
        print(f"  {kind:<15} " + ", ".join(f"{k} {v}" for k, v in row.items()))
    for line in counts.examples:
        print(f"  ! {line}")
    if args.json:
        Path(args.json).write_text(json.dumps(counts.__dict__, indent=2))
    return 0 if counts.false == counts.tracebacks == 0 else 1
