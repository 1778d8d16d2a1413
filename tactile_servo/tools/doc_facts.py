"""The facts the README and ``docs/`` state about the code, each checked against its source.

A fact is a sentence pattern whose numbers the docs give and a function that returns the true
value from the code or the configuration. ``doc_numbers`` counts a number a fact covers as
checked when it is true and lists it as stale when it is not.
"""
from __future__ import annotations

import argparse
import fnmatch
import functools
import inspect
import json
import re
from dataclasses import dataclass
from typing import Any, Callable, Iterator

import numpy as np
import yaml

from tactile_servo.bench.calibration_map import SETTLED_SHARE_MIN, SETTLING_MAX_S
from tactile_servo.core.ball.ddmpc_servo import INPUTS, OUTPUTS
from tactile_servo.core.bottle import metrics
from tactile_servo.core.robot import ARM_JOINT_NAMES, PAD_JOINT_NAMES
from tactile_servo.core.skin_layout import SkinLayout
from tactile_servo.nodes.registry import params_class
from tactile_servo.paths import SOURCE_ROOT, resolve_config_path
from tactile_servo.run.user_errors import USER_ERROR_EXIT_CODE
from tactile_servo.spec.experiment import load_experiment
from tactile_servo.tools import demo

__all__ = ["Fact", "FACTS"]


@dataclass(frozen=True)
class Fact:
    """``pattern``'s named groups ``n``, ``n2``, ... are numbers; ``truth()`` returns their
    true values in the same order, in the units the sentence gives."""

    name: str
    pattern: str
    truth: Callable[[], tuple[float, ...]]
    files: str = "*"
    required: bool = True

    def spans(self, path: str, prose: str) -> Iterator[tuple[tuple[int, int], str | None]]:
        if not fnmatch.fnmatch(path, self.files):
            return
        for match in re.finditer(self.pattern, prose):
            groups = sorted((k for k in match.groupdict() if match.group(k) is not None),
                            key=lambda k: match.start(k))
            try:
                truth = self.truth()
            except Exception as exc:  # a fact that cannot be checked is as bad as a stale one
                yield match.span(), f"{self.name}: cannot be checked: {exc!r}"
                continue
            if len(truth) != len(groups):
                yield match.span(), (f"{self.name}: {len(groups)} numbers in the sentence, "
                                     f"{len(truth)} true values")
                continue
            wrong = [f"{match.group(key)} (the code: {true!r})"
                     for key, true in zip(groups, truth) if not _same(match.group(key), true)]
            yield match.span(), (f"{self.name}: the docs say " + ", ".join(wrong)
                                 if wrong else None)


def _same(written: str, true: Any) -> bool:
    """``written`` is ``true`` rounded to the digits it shows (a name: equal); a whole number
    written stands for a whole number only."""
    if isinstance(true, str):
        return written == true
    decimals = len(written.split(".")[1]) if "." in written else 0
    if not decimals:
        return abs(float(true) - float(written)) <= 1e-9 * max(1.0, abs(float(true)))
    return round(float(true), decimals) == float(written)


@functools.cache
def _node_config(experiment: str, node: str):
    return load_experiment(resolve_config_path(experiment)).config(node, params_class(node))


def _value(experiment: str, dotted: str) -> Any:
    """``node.a.b`` as ``experiment`` runs the node (its defaults where the file is silent)."""
    node, _, path = dotted.partition(".")
    value = _node_config(experiment, node)
    for name in path.split("."):
        value = getattr(value, name)
    return value


def _run(experiment: str):
    return load_experiment(resolve_config_path(experiment)).run


def _config_file(name: str) -> Any:
    return yaml.safe_load(resolve_config_path(name).read_text())


def _default(function: Callable, name: str) -> Any:
    return inspect.signature(function).parameters[name].default


@functools.cache
def _skin_layout():
    return SkinLayout.load(resolve_config_path("skin/forearm_layout.yaml"))


def _skin_tactels() -> int:
    return _skin_layout().count


def _pad_tactels() -> int:
    layout = _value(PAD, "pad_sim.sim.pad.layout")
    return layout.rows * layout.cols


def _taught_steps(name: str) -> int:
    with np.load(resolve_config_path(f"demonstrations/{name}.npz")) as d:
        return len(d["images"])


def _draw_spread_percent(dotted: str) -> float:
    """A uniform draw's half width, in percent of its middle, the same in the training and
    the evaluation set (NaN if they differ)."""
    spreads = set()
    for scenarios in ("scenarios/bottle_train.yaml", "scenarios/bottle_eval.yaml"):
        low, high = _config_file(scenarios)["scenarios"]["draws"][dotted]["uniform"]
        spreads.add(round(100.0 * (high - low) / (high + low), 9))
    return spreads.pop() if len(spreads) == 1 else float("nan")


def _same_spread(*dotted: str) -> float:
    """The spread the draws of ``dotted`` share (NaN if they differ)."""
    spreads = {_draw_spread_percent(d) for d in dotted}
    return spreads.pop() if len(spreads) == 1 else float("nan")


def _readout_scale() -> float:
    """The calibration's read-out effects as a share of the skin's defaults (both the same)."""
    shipped = _config_file(BOTTLE_BASE)["bottle_sim"]["ros__parameters"]["sim"]["skin"]["readout"]
    default = _config_file("bottle_sim.yaml")["bottle_sim"]["ros__parameters"]["sim"]["skin"][
        "readout"]
    shares = {round(shipped[k] / default[k], 6) for k in shipped}
    return shares.pop() if len(shares) == 1 else float("nan")


def _tuning_runs() -> float:
    runs = {json.loads(resolve_config_path(f"experiments/tuned/bottle_{c}_tuned.json")
                       .read_text())["runs"] for c in ("pid", "ddmpc")}
    return runs.pop() if len(runs) == 1 else float("nan")


def _realtime(role: str, key: str) -> Any:
    value = _config_file("realtime_profile.yaml")[role][key]
    return f"SCHED_{value.upper()}" if key == "policy" else value


def _realtime_set(experiment: str, dotted: str) -> float:
    """A value the experiment sets for its real-time runs (``experiment.realtime_sets``)."""
    for item in _run(experiment).realtime_sets:
        key, _, value = item.partition("=")
        if key == dotted:
            return float(value)
    return float("nan")


def _max_gap_s() -> float:
    """The controllers' largest stamp gap before they drop their history (the same in both)."""
    gaps = {_value(DDMPC, "ddmpc_controller.input.max_gap_s"),
            _value(PID, "pid_controller.input.max_gap_s")}
    return gaps.pop() if len(gaps) == 1 else float("nan")


def _arm_joints() -> int:
    return len(ARM_JOINT_NAMES)


def _pad_joints() -> int:
    return len(PAD_JOINT_NAMES)


def _ball_io() -> tuple[int, int]:
    return INPUTS, OUTPUTS


def _common_rate_hz() -> float:
    return _default(metrics.compute_metrics, "common_rate_hz")


def _user_error_exit() -> int:
    return USER_ERROR_EXIT_CODE


def _settling_claim() -> tuple[float, float]:
    """The claim's window and share, the share only while the shipped report says the DDMPC
    settles after fewer pushes than that (what the sentence says)."""
    claims = json.loads((SOURCE_ROOT / "docs" / "claims.json").read_text())
    measured = next(c["measured"] for c in claims if c["id"] == "fig9_settles_after_pushes")
    return SETTLING_MAX_S, (100 * SETTLED_SHARE_MIN if measured < SETTLED_SHARE_MIN
                            else float("nan"))


def _demo() -> tuple[float, float]:
    parser = argparse.ArgumentParser()
    demo.add_arguments(parser)
    world = _config_file(demo.EXPERIMENT_BASE)["bottle_sim"]["ros__parameters"]["sim"]
    return world["skin"]["scan"]["frame_rate_hz"], parser.parse_args([]).duration


DDMPC = "experiments/bottle_ddmpc.yaml"
PID = "experiments/bottle_pid.yaml"
PAD = "experiments/jacobian_object1.yaml"
BOTTLE_BASE = "experiments/base/bottle_250hz.yaml"

FACTS: list[Fact] = [
    Fact("the arm's joints", r"(?P<n>\d+)-DoF arm", lambda: (_arm_joints(),)),
    Fact("the skin's tactels", r"(?P<n>\d+)-tactel (?:piezoresistive )?skin",
         lambda: (_skin_tactels(),)),
    Fact("the skin's pitch", r"\((?P<n>\d+) mm pitch",
         lambda: (1000 * _skin_layout().pitch_m,)),
    Fact("the bottle experiments' rate", r"(?P<n>\d+) Hz,\s+the paper's rate",
         lambda: (_value(DDMPC, "bottle_sim.sim.skin.scan.frame_rate_hz"),)),
    Fact("the pad robot's joints", r"(?P<n>\d+)-DoF robot", lambda: (_pad_joints(),)),
    Fact("the pad's tactels", r"(?P<n>\d+)-tactel pad", lambda: (_pad_tactels(),)),
    Fact("the pad's barometers", r"read by (?P<n>\d+) emulated", lambda: (_pad_tactels(),)),
    Fact("the ball DDMPC's inputs and outputs",
         r"m = (?P<n>\d+) inputs, p = (?P<n2>\d+) outputs", _ball_io),
    Fact("paper 001's step switch", r"switch(?:es)? at NCC >= (?P<n>\d+(?:\.\d+)?)",
         lambda: (_value(PAD, "jacobian_servo.servo.sequencer.ncc_threshold"),)),
    Fact("the tactile velocity's FIR", r"(?P<n>\d+)st-order (?:FIR|low-pass)",
         lambda: (_value(DDMPC, "tactile_features.velocity.fir_order"),)),
    Fact("the PID's tuned derivative gain", r"tuned derivative gain \((?P<n>\d+(?:\.\d+)?) rad",
         lambda: (_value(PID, "pid_controller.pid.kd"),)),
    Fact("the set point", r"the set point, (?P<n>\d+(?:\.\d+)?) m",
         lambda: (_value(DDMPC, "ddmpc_controller.controller.reference_m"),)),
    Fact("the common rate of the total variation", r"same on (?P<n>\d+) Hz samples",
         lambda: (_common_rate_hz(),)),
    Fact("the settling band", r"stays within (?P<n>\d+) mm",
         lambda: (1000 * _run(DDMPC).analysis.settling_band_m,)),
    Fact("the main example's length", r"bottle for (?P<n>\d+) s of sim time",
         lambda: (_run(DDMPC).duration_s,)),
    Fact("object 1's taught steps", r"object 1 \((?P<n>\d+) steps",
         lambda: (_taught_steps("object1"),)),
    Fact("the skin demo's world and length",
         r"world at (?P<n>\d+) Hz without a controller for (?P<n2>\d+) s", _demo),
    Fact("the exit code of an input mistake", r"exit code (?P<n>\d+)",
         lambda: (_user_error_exit(),)),
    Fact("the real-time profile",
         r"the chain at (?P<s>SCHED_[A-Z]+) (?P<n>\d+), the simulator at (?P<s2>SCHED_[A-Z]+) "
         r"(?P<n2>\d+)",
         lambda: (_realtime("control", "policy"), _realtime("control", "priority"),
                  _realtime("simulator", "policy"), _realtime("simulator", "priority"))),
    Fact("the scenarios' spread", r"bottle mass, radius and friction \+-(?P<n>\d+) %",
         lambda: (_same_spread(*(f"bottle_sim.sim.world.bottle.{name}" for name in
                                 ("mass_kg", "radius_m", "lateral_friction"))),)),
    Fact("the DDMPC's horizon, data and rate",
         r"the paper's L = (?P<n>\d+), N = (?P<n2>\d+) and (?P<n3>\d+) Hz",
         lambda: (_value(DDMPC, "ddmpc_controller.controller.ddmpc.horizon"),
                  _value(DDMPC, "ddmpc_controller.controller.ddmpc.data_length"),
                  _value(DDMPC, "bottle_sim.sim.skin.scan.frame_rate_hz"))),
    Fact("the tuning's budget", r"tuned this way \((?P<n>\d+) runs each",
         lambda: (_tuning_runs(),)),
    Fact("the calibration's read-out share", r"read-out effects at (?P<n>\d+(?:\.\d+)?) of their",
         lambda: (_readout_scale(),)),
    Fact("the report's pad scenarios", r"first (?P<n>\d+) evaluation scenarios per object",
         lambda: (_config_file("reproduce.yaml")["full"]["pad_eval_count"],)),
    Fact("the pad's array", r"(?P<n>\d+) rows \(across the object\) x (?P<n2>\d+) columns "
         r"\(along it\) at (?P<n3>\d+) mm",
         lambda: (_value(PAD, "pad_sim.sim.pad.layout.rows"),
                  _value(PAD, "pad_sim.sim.pad.layout.cols"),
                  1000 * _value(PAD, "pad_sim.sim.pad.layout.pitch_m"))),
    Fact("the pad's elastomer and frame rate",
         r"elastomer stiffness (?P<n>\d+) N/m as PyBullet contact compliance, (?P<n2>\d+) Hz",
         lambda: (_value(PAD, "pad_sim.sim.world.physics.pad_stiffness_n_m"),
                  _value(PAD, "pad_sim.sim.pad.layout.frame_rate_hz"))),
    Fact("a stale tilt in real time", r"tilt older than\s+\((?P<n>\d+) ms, sim time\)",
         lambda: (1000 * _realtime_set(DDMPC, "forearm_ik.stale.timeout_s"),)),
    Fact("the levelling rate", r"levels the forearm\*\* at\s+\((?P<n>\d+(?:\.\d+)?) rad/s\)",
         lambda: (_value(DDMPC, "forearm_ik.stale.level_rate_rad_s"),)),
    Fact("the controllers' input gap", r"stamp gap over\s+\((?P<n>\d+) ms\)",
         lambda: (1000 * _max_gap_s(),)),
    Fact("Fig. 9's settling claim",
         r"settles within (?P<n>\d+) s after fewer than (?P<n2>\d+) % of the pushes",
         _settling_claim),
]
