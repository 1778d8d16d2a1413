"""``tactile-servo bench fuzz-experiments --cases N``: experiment files mutated from the shipped
ones, each run in process for a moment; prints how many ran, how many were refused in one line
and how many gave a traceback (the target: none).

A mutation (:func:`mutate_document`) changes one entry of a shipped file's tree to junk
(:data:`JUNK`: None, negative, zero, huge, NaN, a string, a list, a mapping, a bool), drops it,
or adds an unknown entry beside it. The mutant runs as ``tactile-servo experiment FILE
--driver in-process --duration 0.1`` does (:func:`tactile_servo.run.run`). No ROS.
"""
from __future__ import annotations

import argparse
import random
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from tqdm import tqdm

from tactile_servo.paths import config_dir
from tactile_servo.run import run
from tactile_servo.run.user_errors import USER_ERRORS
from tactile_servo.spec.arguments import COUNT, SECONDS, SEED

__all__ = ["JUNK", "shipped_experiments", "mutate_document", "ExperimentFuzzCounts",
           "fuzz_experiments", "add_arguments", "main"]

JUNK = (None, -1, 0, 1e308, -1e308, float("nan"), "abc", [], {}, [1, "a"], True, 10**12)


def shipped_experiments() -> list[Path]:
    """The experiment files of config/experiments/ (not its subfolders)."""
    return sorted((config_dir() / "experiments").glob("*.yaml"))


def mutate_document(doc: dict, rng: random.Random, junk=None) -> tuple[dict, str]:
    """``doc`` (a parsed experiment file) with one entry changed to junk, dropped or joined by
    an unknown one; and what was done, in words."""
    paths: list[tuple] = []

    def walk(node, path):
        if isinstance(node, dict):
            for key, value in node.items():
                paths.append(path + (key,))
                walk(value, path + (key,))

    walk(doc, ())
    path = rng.choice(paths)
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    value = rng.choice(JUNK) if junk is None else junk
    kind = rng.choice(("change", "drop", "add"))
    where = ".".join(map(str, path))
    if kind == "change":
        parent[path[-1]] = value
        return doc, f"{where} = {value!r}"
    if kind == "drop":
        del parent[path[-1]]
        return doc, f"{where} dropped"
    parent[f"{path[-1]}_extra"] = value
    return doc, f"{where}_extra = {value!r} added"


@dataclass
class ExperimentFuzzCounts:
    cases: int = 0
    ran: int = 0
    refused: int = 0
    tracebacks: int = 0
    examples: list[str] = field(default_factory=list)


def fuzz_experiments(cases: int, seed: int = 0, duration_s: float = 0.1,
                     progress: bool = True) -> ExperimentFuzzCounts:
    """``cases`` mutants run in process (module docstring)."""
    rng = random.Random(seed)
    files = shipped_experiments()
    counts = ExperimentFuzzCounts()
    with tempfile.TemporaryDirectory() as tmp:
        for k in tqdm(range(cases), unit="file", desc="fuzz-experiments", disable=not progress):
            source = rng.choice(files)
            doc, what = mutate_document(yaml.safe_load(source.read_text()), rng)
            path = Path(tmp) / f"mutant-{k}.yaml"  # its extends and files resolve from config/
            path.write_text(yaml.safe_dump(doc))
            counts.cases += 1
            try:
                run(path, Path(tmp) / f"run-{k}", driver="in-process", duration_s=duration_s,
                    overwrite=True, figures=False)
            except USER_ERRORS as exc:
                if "\n" in str(exc).strip():
                    counts.tracebacks += 1
                    counts.examples.append(f"{source.name}: {what}: a message of lines")
                else:
                    counts.refused += 1
            except Exception as exc:  # noqa: BLE001 - what the fuzz is looking for
                counts.tracebacks += 1
                if len(counts.examples) < 10:
                    counts.examples.append(f"{source.name}: {what}: {type(exc).__name__}: "
                                           f"{str(exc)[:200]}")
            else:
                counts.ran += 1
    return counts


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cases", type=COUNT, default=1000, help="mutants (default 1000)")
    parser.add_argument("--seed", type=SEED, default=0, help="the mutations' seed")
    parser.add_argument("--duration", type=SECONDS, default=0.1,
                        help="sim seconds each mutant runs (default 0.1)")


def main(args: argparse.Namespace) -> int:
    counts = fuzz_experiments(args.cases, args.seed, args.duration)
    print(f"{counts.cases} mutated experiment files: {counts.ran} ran, {counts.refused} "
          f"refused in one line, {counts.tracebacks} tracebacks")
    for line in counts.examples:
        print(f"  ! {line}")
    return 0 if counts.tracebacks == 0 else 1
