"""Joint position commands (no ROS): validated, merged by name, the last valid one held.

:class:`JointCommandInput` is the simulators' rule for their ``joint_commands`` input, in the
node and in process alike: a bad command is rejected naming the field and the last valid one
holds. :class:`CommandAnswer` is what a commanding stage (the simulator's input, the IKs) answers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.errors import InputError, Rejection

__all__ = ["CommandError", "JointLimits", "merge_joint_command", "CommandAnswer",
           "JointCommandInput", "LAST_VALID_HELD", "LAST_VALID_REPEATED",
           "ForwardCommandConfig", "joint_order"]

LAST_VALID_HELD = "last valid command held"  # a simulator: the world keeps acting on it
LAST_VALID_REPEATED = "last valid command repeated"  # an IK: it is published again


@dataclass
class ForwardCommandConfig:
    """A second output of an IK for a ros2_control ``forward_command_controller``: the same
    positions as std_msgs/Float64MultiArray, in the controller's joint order."""

    topic: str = param("", "also publish every joint command as std_msgs/Float64MultiArray on "
                       "this topic (a forward_command_controller's, e.g. "
                       "forward_position_controller/commands); '' = off")
    joints: list[str] = param([], "the order of data[] (the controller's joints parameter): "
                              "joints of this robot, each once; [] = the robot's own order")


def joint_order(robot: Sequence[str], wanted: Sequence[str]) -> np.ndarray:
    """Indices into ``robot``'s joints for the order ``wanted`` ([] = ``robot``'s own);
    ConfigError names ``joints`` if one is not the robot's or comes twice."""
    if not wanted:
        return np.arange(len(robot))
    unknown = [n for n in wanted if n not in robot]
    if unknown or len(set(wanted)) != len(wanted):
        raise ConfigError("joints", list(wanted), f"joints of {list(robot)}, each at most once")
    return np.array([list(robot).index(n) for n in wanted])


class CommandError(InputError):
    """A command was rejected; ``field`` names the offending message field."""


@dataclass(frozen=True)
class JointLimits:
    names: tuple[str, ...]
    lower: np.ndarray  # rad
    upper: np.ndarray  # rad


def merge_joint_command(names: Sequence[str], positions: Sequence[float], limits: JointLimits,
                        previous: np.ndarray) -> np.ndarray:
    """The full command vector after applying a (possibly partial) named position command.

    Joints not named keep their ``previous`` command. Raises :class:`CommandError` on length
    mismatch, unknown or repeated names, non-finite or out-of-limit positions; nothing is applied
    then.
    """
    names, positions = list(names), list(positions)
    if not names:
        raise CommandError("name", "is empty")
    if len(names) != len(positions):
        raise CommandError("position", f"has {len(positions)} values for {len(names)} names")
    index = {n: i for i, n in enumerate(limits.names)}
    out = np.array(previous, dtype=float)
    seen = set()
    for k, (name, q) in enumerate(zip(names, positions)):
        if name not in index:
            raise CommandError(f"name[{k}]", f"unknown joint '{name}' (known: "
                                              f"{', '.join(limits.names)})")
        if name in seen:
            raise CommandError(f"name[{k}]", f"joint '{name}' given twice")
        seen.add(name)
        i = index[name]
        if not math.isfinite(q):
            raise CommandError(f"position[{k}]", f"{q} for joint '{name}' is not finite")
        if not limits.lower[i] <= q <= limits.upper[i]:
            raise CommandError(f"position[{k}]", f"{q:.4g} rad for joint '{name}' is outside its "
                                                 f"limits [{limits.lower[i]:.4g}, "
                                                 f"{limits.upper[i]:.4g}] rad")
        out[i] = q
    return out


@dataclass(frozen=True)
class CommandAnswer:
    """A stage's joint command after an input: the new one, or with ``rejected`` the last valid
    one again (None before any)."""

    positions: np.ndarray | None
    rejected: Rejection | None = None


class JointCommandInput:
    """A simulator's ``joint_commands`` input: :meth:`accept` merges a (partial) named command
    into the last valid one; a bad one is rejected and the last valid command holds."""

    def __init__(self, limits: JointLimits, initial: np.ndarray):
        self.limits = limits
        self.positions = np.asarray(initial, dtype=float).copy()

    def accept(self, names: Sequence[str], positions: Sequence[float]) -> CommandAnswer:
        try:
            self.positions = merge_joint_command(names, positions, self.limits, self.positions)
        except CommandError as exc:
            return CommandAnswer(self.positions, Rejection(exc, LAST_VALID_HELD))
        return CommandAnswer(self.positions)
