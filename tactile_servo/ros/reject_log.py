"""The log of a node's rejected input: counted per topic and field, each distinct field logged
at most once per second (a flood of bad messages does not flood the log)."""
from __future__ import annotations

import math
import time

from tactile_servo.core.errors import Rejection

__all__ = ["RejectLog"]


class RejectLog:
    def __init__(self, logger, period_s: float = 1.0):
        self.logger = logger
        self.period_s = period_s
        self.count = 0
        self.by_field: dict[tuple[str, str], int] = {}  # (topic, field) -> rejections
        self._last: dict[tuple[str, str], float] = {}

    def counts(self) -> dict[str, int]:
        """``rejected_messages`` and ``rejected.<topic>.<field>``: what /diagnostics reports."""
        return {"rejected_messages": self.count,
                **{f"rejected.{topic}.{field}": n
                   for (topic, field), n in sorted(self.by_field.items())}}

    def reject(self, topic: str, rejection: Rejection) -> None:
        """A message on ``topic`` was rejected (and the stage did ``rejection.action``)."""
        self.count += 1
        key = (topic, rejection.field)
        self.by_field[key] = self.by_field.get(key, 0) + 1
        now = time.monotonic()
        if now - self._last.get(key, -math.inf) >= self.period_s:
            self._last[key] = now
            self.logger.error(f"rejected message on '{topic}' ({self.count} so far): "
                              f"{rejection}")
