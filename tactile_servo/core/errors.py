"""Rejected input: the error that names the offending field, and what a stage did instead.

Every stage of a servo chain (features, controller, IK, the simulator's joint commands) rejects
bad input, never repairs it, and answers with a rule of its own: skip the frame, repeat the last
command, hold the last valid command. The stage applies the rule and says so in its answer (a
:class:`Rejection`), so the node that wraps it only logs and publishes, and the in-process driver
calls the same rule instead of copying it.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["InputError", "FrameError", "Rejection"]


class InputError(ValueError):
    """Input that is rejected (never repaired); ``field`` names the message field."""

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"field '{field}': {reason}")


class FrameError(InputError):
    """A sensor frame (a pressure image) cannot be used; ``field`` names the offending field."""


@dataclass(frozen=True)
class Rejection:
    """An input a stage refused, and the rule it applied instead (e.g. "frame skipped")."""

    error: InputError
    action: str

    @property
    def field(self) -> str:
        return self.error.field

    def __str__(self) -> str:
        return f"{self.error}; {self.action}"
