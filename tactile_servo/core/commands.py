"""Validation of joint position commands (no ROS): reject, never repair, bad commands."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tactile_servo.core.errors import InputError

__all__ = ["CommandError", "JointLimits", "merge_joint_command"]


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
