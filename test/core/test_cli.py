"""The command line: every subcommand builds its arguments and answers --help, the commands the
README shows parse, and the options several commands share are parsed one way."""
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tactile_servo.cli import COMMANDS, build_parser, main
from tactile_servo.core.config import ConfigError
from tactile_servo.spec.experiment import one_line

ROOT = Path(__file__).resolve().parents[2]


def commands(table=COMMANDS, prefix=()):
    for name, (target, _) in table.items():
        if isinstance(target, dict):
            yield from commands(target, prefix + (name,))
        else:
            yield prefix + (name,)


@pytest.mark.parametrize("command", list(commands()), ids=" ".join)
def test_every_subcommand_answers_help(command, capsys):
    with pytest.raises(SystemExit) as done:
        main([*command, "--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: tactile-servo {' '.join(command)}"), out[:200]


def test_the_installed_console_script_answers_help():
    exe = shutil.which("tactile-servo", path=str(Path(sys.executable).parent))
    result = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    for name in COMMANDS:
        assert name in result.stdout


def readme_commands() -> list[str]:
    """Every ``tactile-servo ...`` command in the README's code blocks (fenced or indented;
    continued lines joined; up to a ``&&``): what a user copies."""
    text = (ROOT / "README.md").read_text().replace("\\\n", " ")
    blocks = re.findall(r"^```\w*\n(.*?)^```", text, flags=re.M | re.S)
    blocks += re.findall(r"^ {4,}(\S.*)$", text, flags=re.M)
    found = [m.split("&&")[0] for block in blocks
             for m in re.findall(r"(?:\.venv/bin/)?tactile-servo (.+)", block)]
    return sorted({" ".join(c.split()) for c in found})


def test_the_readme_shows_commands_and_they_parse():
    lines = readme_commands()
    assert len(lines) >= 5, lines
    parser = build_parser()
    for line in lines:
        try:
            parser.parse_args(line.split())
        except SystemExit:
            pytest.fail(f"the README's `tactile-servo {line}` does not parse")
        missing = [w for w in line.split() if w.startswith("config/") and not (ROOT / w).exists()]
        assert not missing, f"the README's `tactile-servo {line}` names missing {missing}"


def test_seeds_are_parsed_one_way_by_every_command_that_takes_them(capsys):
    parser = build_parser()
    for words in (["compare", "a.yaml", "--out", "x"], ["bench", "realtime"]):
        assert parser.parse_args(words + ["--seeds", "3,1,2"]).seeds == [3, 1, 2]
        assert parser.parse_args(words).seeds == [1, 2, 3, 4, 5]
        with pytest.raises(SystemExit):
            parser.parse_args(words + ["--seeds", "1,x"])
        assert "comma-separated integers" in capsys.readouterr().err


def test_the_layouts_are_the_graph_drivers_own_in_every_command():
    from tactile_servo.run import LAYOUTS

    parser = build_parser()
    for words in (["experiment", "a.yaml", "--out", "x"], ["sweep", "a.yaml", "--scenarios",
                                                             "s.yaml", "--out", "x"],
                  ["bench", "sweep"], ["compare", "a.yaml", "--out", "x"]):
        for layout in LAYOUTS:
            assert parser.parse_args(words + ["--layout", layout]).layout == layout
        with pytest.raises(SystemExit):
            parser.parse_args(words + ["--layout", "cluster"])


@pytest.mark.parametrize("argv, says, error", [
    (["experiment", "experiments/nope.yaml", "--out", "{tmp}"],
     r"experiment file 'experiments/nope\.yaml' not found .*did you mean", FileNotFoundError),
    (["experiment", "experiments/bottle_pid.yaml", "--out", "{tmp}", "--set", "garbage"],
     r"'--set garbage'.*node\.param=value", ConfigError),
    (["experiment", "experiments/bottle_pid.yaml", "--out", "{tmp}", "--driver", "in-process",
      "--set", "pid_controller.pid.kpp=1"],
     r"'--set pid_controller\.pid\.kpp'.*unknown; did you mean pid\.kp", ConfigError),
    (["experiment", "experiments/bottle_pid.yaml", "--out", "{tmp}", "--set",
      "pid_controller.pid.kp=[1"], r"'--set pid_controller\.pid\.kp=\[1'.*a YAML value",
     ConfigError),
    (["experiment", "{tmp}/typo.yaml", "--out", "{tmp}", "--driver", "in-process"],
     r"typo\.yaml: pid_controller\.pid\.kdd'.*did you mean pid\.kd", ConfigError),
    (["experiment", "{tmp}/broken.yaml", "--out", "{tmp}"], r"broken\.yaml'.*a YAML experiment",
     ConfigError),
    (["analyze", "{tmp}/no_bag", "--out", "{tmp}/report"], r"no_bag", FileNotFoundError),
    (["launch-file", "experiments/bottle_pdi.yaml"], r"bottle_pdi\.yaml' not found",
     FileNotFoundError),
    (["experiment", "experiments/bottle_pid.yaml", "--out", "{tmp}", "--pin-simulator", "99"],
     r"'--pin-simulator' = 99 .*one of the CPUs", ConfigError),
])
def test_an_input_mistake_is_one_line_with_exit_code_2_and_debug_shows_the_traceback(
        tmp_path, capsys, argv, says, error):
    base = Path(__file__).resolve().parents[2] / "config" / "experiments" / "bottle_pid.yaml"
    (tmp_path / "typo.yaml").write_text(base.read_text().replace("kd:", "kdd:").replace(
        "extends: experiments/", f"extends: {base.parent}/"))
    (tmp_path / "broken.yaml").write_text("experiment: [unclosed\n")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"tactile-servo {argv[0]}: error: "), err
    assert re.search(says, err), err
    assert "Traceback" not in err
    with pytest.raises(error) as raised:  # --debug: the exception itself, for a bug report
        main(["--debug", *argv])
    assert type(raised.value) is error  # not a subclass standing in for it
    # the very error the one line reported, not another one raised on the way
    assert err == f"tactile-servo {argv[0]}: error: {one_line(raised.value)}\n"
