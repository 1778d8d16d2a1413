"""``tactile-servo bench mutation [--per-module N]``: do the tests notice a wrong line? Prints,
per module, how many one-line mutants its tests kill, and the survivors.

A mutant changes one operator or constant of a core module (:data:`OPERATORS`): a comparison
turned around or made (non-)strict, ``+``/``-`` and ``*``/``/`` swapped, a unary minus dropped,
``and``/``or`` swapped, ``min``/``max`` swapped, a number off by one (0 -> 1), True/False
swapped. Each runs, in a copy of the source tree (the working tree is never touched), against
the tests that cover its module (:data:`MODULES`); a test that fails (or a run 5 times as slow
as the unmutated one: a loop that no longer ends) kills it. A survivor is a change the tests
cannot tell from the code: either a test to write, or an equivalent change (the note says
which). Needs the source checkout (its ``test/`` folder) and pytest; no ROS.
"""
from __future__ import annotations

import argparse
import ast
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from tqdm import tqdm

from tactile_servo.spec.arguments import COUNT, SEED

__all__ = ["MODULES", "OPERATORS", "Mutant", "mutants_of", "run_mutants", "add_arguments",
           "main"]

# each module and the tests that cover it (the tests a mutant of it has to fail); the shipped
# parameter files pin every default, range and live flag of the configuration dataclasses
SHIPPED_PARAMETERS = ("test/core/test_config.py::"
                      "test_the_shipped_parameter_files_are_what_the_dataclasses_generate")
MODULES = {
    "tactile_servo/core/bottle/ddmpc.py": ["test/core/test_ddmpc.py",
                                           "test/core/test_ddmpc_servo.py",
                                           "test/core/test_ddmpc_law.py", SHIPPED_PARAMETERS],
    "tactile_servo/core/bottle/pid.py": ["test/core/test_pid.py", "test/core/test_faults.py",
                                         SHIPPED_PARAMETERS],
    "tactile_servo/core/pad/jacobian_servo.py": ["test/core/test_tactile_jacobian.py",
                                                 "test/core/test_jacobian_servo_rules.py",
                                                 "test/core/test_pad_safety.py",
                                                 "test/core/test_pad_loop.py",
                                                 SHIPPED_PARAMETERS],
    "tactile_servo/core/bottle/metrics.py": ["test/core/test_metrics.py",
                                             "test/core/test_bottle_analysis.py"],
    "tactile_servo/analysis/pad.py": ["test/core/test_pad_scoring.py",
                                      "test/core/test_pad_loop.py"],
}

SWAPS = {ast.Lt: ast.GtE, ast.GtE: ast.Lt, ast.Gt: ast.LtE, ast.LtE: ast.Gt,
         ast.Eq: ast.NotEq, ast.NotEq: ast.Eq, ast.Add: ast.Sub, ast.Sub: ast.Add,
         ast.Mult: ast.Div, ast.Div: ast.Mult, ast.And: ast.Or, ast.Or: ast.And}
STRICTNESS = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt}
OPERATORS = ("negate comparison", "strictness", "swap arithmetic", "swap boolean",
             "drop unary minus", "min/max", "number", "true/false")
SLOWER_IS_HUNG = 5.0  # a mutant's tests this many times slower than the original's: killed


@dataclass(frozen=True)
class Mutant:
    module: str
    line: int
    operator: str
    before: str
    after: str
    index: int  # which mutation site of the module (in ast.walk order), for reproducing it


def _sites(tree: ast.AST):
    """(node, operator name, apply) for every mutable spot; ``apply()`` mutates in place and
    returns an undo."""
    docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                  if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef,
                                    ast.AsyncFunctionDef))
                  and n.body and isinstance(n.body[0], ast.Expr)
                  and isinstance(n.body[0].value, ast.Constant)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for k, op in enumerate(node.ops):
                for name, table in (("negate comparison", SWAPS), ("strictness", STRICTNESS)):
                    if type(op) in table:
                        yield node, name, _setter(node.ops, k, table[type(op)]())
        elif isinstance(node, ast.BinOp) and type(node.op) in SWAPS:
            yield node, "swap arithmetic", _setter_attr(node, "op", SWAPS[type(node.op)]())
        elif isinstance(node, ast.BoolOp):
            yield node, "swap boolean", _setter_attr(node, "op", SWAPS[type(node.op)]())
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            yield node, "drop unary minus", _setter_attr(node, "op", ast.UAdd())
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id in ("min", "max"):
            other = "max" if node.func.id == "min" else "min"
            yield node, "min/max", _setter_attr(node.func, "id", other)
        elif isinstance(node, ast.Attribute) and node.attr in ("minimum", "maximum") and \
                isinstance(node.value, ast.Name) and node.value.id == "np":
            other = "maximum" if node.attr == "minimum" else "minimum"
            yield node, "min/max", _setter_attr(node, "attr", other)
        elif isinstance(node, ast.Constant) and id(node) not in docstrings:
            if isinstance(node.value, bool):
                yield node, "true/false", _setter_attr(node, "value", not node.value)
            elif isinstance(node.value, (int, float)):
                new = 1 if node.value == 0 else node.value + 1 if isinstance(node.value, int) \
                    else node.value * 2
                yield node, "number", _setter_attr(node, "value", new)


def _setter(seq: list, k: int, value):
    def apply():
        old = seq[k]
        seq[k] = value

        def undo():
            seq[k] = old
        return undo
    return apply


def _setter_attr(obj, attr: str, value):
    def apply():
        old = getattr(obj, attr)
        setattr(obj, attr, value)

        def undo():
            setattr(obj, attr, old)
        return undo
    return apply


def mutants_of(module: str, source: str) -> list[tuple[Mutant, str]]:
    """Every mutant of ``module`` (its path) with its mutated source."""
    tree = ast.parse(source)
    lines = source.splitlines()
    out = []
    for index, (node, operator, apply) in enumerate(list(_sites(tree))):
        undo = apply()
        try:
            mutated, after = ast.unparse(tree), ast.unparse(node)
        finally:
            undo()
        line = getattr(node, "lineno", 0)
        text = lines[line - 1].strip() if line else ""
        out.append((Mutant(module, line, operator, text, after, index), mutated))
    return out


def _copy_tree(root: Path, target: Path) -> None:
    """The source tree without git, virtual environments, bytecode and run outputs."""
    skip = shutil.ignore_patterns(".git", ".venv", "__pycache__", "*.egg-info", "runs", ".ci")
    shutil.copytree(root, target, ignore=skip, dirs_exist_ok=True)


def _pytest(tree: Path, tests: list[str], timeout_s: float | None) -> tuple[bool, float]:
    """(passed, seconds) of the tests in the copy ``tree`` (its package first on the path)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    start = time.monotonic()
    try:
        result = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                                 "no:cacheprovider", *tests], cwd=tree, env=env,
                                capture_output=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return False, time.monotonic() - start
    return result.returncode == 0, time.monotonic() - start


def run_mutants(root: str | Path, per_module: int | None, seed: int = 0,
                modules: dict[str, list[str]] = MODULES, progress: bool = True) -> dict:
    """Mutants of each module (``per_module`` drawn at random with ``seed``; None: all) run
    against its tests in a copy of ``root``. Returns per module: mutants, killed, survivors."""
    root = Path(root)
    rng = random.Random(seed)
    report: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        _copy_tree(root, tree)
        plan = []
        for module, tests in modules.items():
            source = (root / module).read_text()
            every = mutants_of(module, source)
            chosen = every if per_module is None or per_module >= len(every) else \
                sorted(rng.sample(every, per_module), key=lambda mm: mm[0].index)
            passed, seconds = _pytest(tree, tests, None)
            if not passed:
                raise RuntimeError(f"the tests of {module} fail before any mutation: {tests}")
            report[module] = {"tests": tests, "sites": len(every), "mutants": len(chosen),
                              "killed": 0, "survivors": [], "baseline_s": round(seconds, 1)}
            plan += [(module, tests, seconds, mutant, mutated) for mutant, mutated in chosen]
        for module, tests, seconds, mutant, mutated in tqdm(plan, unit="mutant", desc="mutants",
                                                            disable=not progress):
            path = tree / module
            cache = path.parent / "__pycache__"
            original = path.read_text()
            try:
                path.write_text(mutated)
                shutil.rmtree(cache, ignore_errors=True)  # no stale bytecode of either text
                passed, _ = _pytest(tree, tests, SLOWER_IS_HUNG * seconds + 10.0)
            finally:
                path.write_text(original)
                shutil.rmtree(cache, ignore_errors=True)
            if passed:
                report[module]["survivors"].append(asdict(mutant))
            else:
                report[module]["killed"] += 1
    for row in report.values():
        row["score"] = row["killed"] / row["mutants"] if row["mutants"] else None
    return report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--per-module", type=COUNT, default=40,
                        help="mutants drawn per module (default 40; --all for every one)")
    parser.add_argument("--all", action="store_true", help="every mutant of every module")
    parser.add_argument("--seed", type=SEED, default=0, help="which mutants are drawn")
    parser.add_argument("--module", action="append", choices=sorted(MODULES),
                        help="only this module (repeatable)")
    parser.add_argument("--json", help="write the report to this JSON file")


def main(args: argparse.Namespace) -> int:
    root = Path(__file__).resolve().parents[2]
    if not (root / "test").is_dir():
        print(f"tactile-servo bench mutation: needs the source checkout's test/ beside "
              f"{root / 'tactile_servo'}", file=sys.stderr)
        return 2
    modules = {m: MODULES[m] for m in args.module} if args.module else MODULES
    report = run_mutants(root, None if args.all else args.per_module, args.seed, modules)
    killed = sum(r["killed"] for r in report.values())
    total = sum(r["mutants"] for r in report.values())
    print(f"{killed} of {total} mutants killed ({killed / max(total, 1):.0%})")
    for module, row in report.items():
        print(f"  {module}: {row['killed']} / {row['mutants']} killed of {row['sites']} sites "
              f"({row['score']:.0%}), tests {row['baseline_s']} s")
        for s in row["survivors"]:
            print(f"    survived: line {s['line']} {s['operator']}: {s['before']}  ->  "
                  f"{s['after']}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    return 0
