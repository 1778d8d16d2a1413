"""Every input fuzzed: command lines (every subcommand's numbers, missing files) and experiment
files mutated from the shipped ones. Each case either runs honestly or is refused with exit
code 2 and one line; never a traceback, never an invalid argument accepted. (Their long forms:
``tactile-servo bench fuzz-experiments``; damaged bags: ``tactile-servo bench fuzz-bags``, its
fast form in test/graph/test_closed_loop.py.)"""
import argparse
import math
import random
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tactile_servo.bench.fuzz_experiments import JUNK, mutate_document, shipped_experiments
from tactile_servo.cli import build_parser, main as cli_main
from tactile_servo.spec.arguments import Number, Numbers

ROOT = Path(__file__).resolve().parents[2]


def _leaves(parser: argparse.ArgumentParser, prefix=()):
    """(command words, parser) of every leaf subcommand."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield prefix, parser
        return
    for name, sub in subs[0].choices.items():
        yield from _leaves(sub, prefix + (name,))


LEAVES = dict(_leaves(build_parser()))


def _number_type(action):
    t = action.type
    return t.each if isinstance(t, Numbers) else t if isinstance(t, Number) else None


def _placeholder(action, tmp: Path) -> list[str]:
    """A valid value for a required argument (a file that does not exist for paths)."""
    if action.choices:
        return [str(next(iter(action.choices)))]
    number = _number_type(action)
    if number is not None:
        return [str(number.low if number.low is not None and not number.low_open else 1)]
    return [str(tmp / "missing.yaml")]


def _required(parser, tmp: Path) -> list[str]:
    argv = []
    for a in parser._actions:
        if a.option_strings and a.required:
            argv += [a.option_strings[0]] + _placeholder(a, tmp)
        elif not a.option_strings and a.dest != "help" and a.nargs != 0:
            argv += _placeholder(a, tmp)
    return argv


NUMERIC = [(words, a) for words, p in LEAVES.items() for a in p._actions
           if _number_type(a) is not None and a.option_strings]


def test_every_number_of_every_command_declares_its_kind_and_range():
    bare = [f"{' '.join(w)} {a.option_strings or a.dest}" for w, p in LEAVES.items()
            for a in p._actions if a.type in (int, float)]
    assert not bare, bare
    assert len(NUMERIC) >= 60


VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10**12, max_value=10**12).map(str),
    st.sampled_from(["", "abc", "1e400", "-0", "0", "1", "0.5", "-1", "nan", "inf", "1,2",
                     "0x10", " 3", "2147483648", "1_000"]))


@settings(max_examples=1200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=st.integers(min_value=0, max_value=len(NUMERIC) - 1), text=VALUES)
def test_a_number_out_of_its_range_is_refused_before_anything_runs(tmp_path_factory, case,
                                                                   text):
    words, action = NUMERIC[case]
    parser = LEAVES[words]
    tmp = tmp_path_factory.getbasetemp()
    option = action.option_strings[0] if action.option_strings else None
    base = _required(parser, tmp)
    argv = base + [f"{option}={text}"]  # "=": a value that starts with "-" stays a value
    number = _number_type(action)
    try:
        if isinstance(action.type, Numbers):
            values = [number.kind(v) for v in text.split(",")]
        else:
            values = [number.kind(text)]
        valid = bool(text.strip()) and all(number.accepts(float(v)) for v in values) and \
            (not action.choices or values[0] in action.choices)
    except (TypeError, ValueError, OverflowError):
        valid = False
    try:
        parsed = parser.parse_args(argv)
    except SystemExit as exc:
        assert exc.code == 2 and not valid, (words, option, text)
    else:
        assert valid, (words, option, text, getattr(parsed, action.dest))
        value = getattr(parsed, action.dest)
        assert all(math.isfinite(v) for v in (value if isinstance(value, list) else [value]))


# the commands that read a file or a folder named by a positional argument
FILE_COMMANDS = [w for w, p in LEAVES.items()
                 if any(not a.option_strings and not a.choices and a.nargs != 0
                        and _number_type(a) is None for a in p._actions)]


@pytest.mark.parametrize("words", FILE_COMMANDS, ids=" ".join)
def test_a_missing_input_file_is_one_line_and_exit_2(tmp_path, capsys, words):
    argv = list(words) + _required(LEAVES[words], tmp_path)
    code = cli_main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("tactile-servo "), (argv, err)


def test_a_negative_duration_is_refused_naming_it(capsys):
    with pytest.raises(SystemExit) as exc:
        cli_main(["experiment", "config/experiments/bottle_pid.yaml", "--out", "/tmp/x",
                  "--duration", "-5"])
    assert exc.value.code == 2
    assert "argument --duration: '-5' is not a finite number in (0, 86400]" in \
        capsys.readouterr().err


def test_a_file_of_random_bytes_is_no_bag_one_line_exit_2(tmp_path, capsys):
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "bag_0.mcap").write_bytes(random.Random(3).randbytes(100_000))
    code = cli_main(["analyze", str(tmp_path / "bag"), "--experiment",
                     "config/experiments/bottle_pid.yaml", "--seed", "3", "--out",
                     str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "not an MCAP recording" in err[0]
    assert not (tmp_path / "out" / "metrics.json").exists()


SHIPPED = shipped_experiments()


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(which=st.integers(min_value=0, max_value=len(SHIPPED) - 1), seed=st.integers(0, 10**6),
       junk=st.sampled_from(JUNK))
def test_a_mutated_experiment_file_runs_or_is_refused_in_one_line(tmp_path, capsys, which,
                                                                   seed, junk):
    source = SHIPPED[which]
    doc, _ = mutate_document(yaml.safe_load(source.read_text()), random.Random(seed), junk)
    path = tmp_path / f"mutant_{seed}.yaml"  # its extends and files resolve from config/
    path.write_text(yaml.safe_dump(doc))
    code = cli_main(["experiment", str(path), "--driver", "in-process", "--duration", "0.1",
                     "--out", str(tmp_path / "run"), "--overwrite"])
    captured = capsys.readouterr()
    errors = [line for line in captured.err.strip().splitlines()
              if line.startswith("tactile-servo ")]
    if code == 0:
        assert (tmp_path / "run" / "metrics.json").is_file()
    else:
        assert code == 2 and len(errors) == 1, captured.err[-2000:]


@pytest.mark.parametrize("section, named", [
    ("experiment:\n  ros__parameters:\n    extends: experiments/bottle_pid.yaml\n"
     "  ros__parameters_extra: abc\n", "experiment"),
    ("bottle_sim:\n  ros__parameters: []\n", "bottle_sim"),
    ("bottle_sim: 3\n", "bottle_sim"),
])
def test_a_node_section_that_is_not_only_its_parameters_is_refused_naming_it(
        tmp_path, capsys, section, named):
    """What rcl would refuse in a parameter file: a key beside ``ros__parameters`` (it reads as
    a namespace with a value), or parameters that are no mapping. A run would otherwise go on
    without them, silently."""
    head = "" if section.startswith("experiment") else \
        "experiment:\n  ros__parameters:\n    extends: experiments/bottle_pid.yaml\n"
    path = tmp_path / "bad.yaml"
    path.write_text(head + section)
    code = cli_main(["experiment", str(path), "--driver", "in-process", "--duration", "0.1",
                     "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and f"bad.yaml: {named}'" in err[0], err
    assert not (tmp_path / "run" / "metrics.json").exists()
