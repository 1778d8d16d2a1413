"""Error logging for rejected input: every distinct field at most once per second."""
from __future__ import annotations

import math
import time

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

    def reject(self, topic: str, field: str, message: str, action: str = "") -> None:
        self.count += 1
        key = (topic, field)
        self.by_field[key] = self.by_field.get(key, 0) + 1
        now = time.monotonic()
        if now - self._last.get(key, -math.inf) >= self.period_s:
            self._last[key] = now
            suffix = f"; {action}" if action else ""
            self.logger.error(f"rejected message on '{topic}' ({self.count} so far): "
                              f"{message}{suffix}")
