"""The error type for rejected input: it names the offending message field."""
from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """Input that is rejected (never repaired); ``field`` names the message field."""

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"field '{field}': {reason}")
