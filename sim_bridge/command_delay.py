"""Latency in lockstep: a joint command acts a set delay after the sample time it answers.

A real chain (skin scan, features, controller, IK, transport) takes time; lockstep runs have only
the scan's own (a command computed from a frame acts from the first physics step after the
scan). With a delay ``d``, a command stamped ``t`` (the features' row sample time, which
controller and IK pass on) acts from the first physics step at or after ``t + d``, or the first
after it arrives if that is later, so lockstep stays deterministic and carries the delay a real
chain has (the real-time graph's, measured by ``tactile-servo bench realtime``). With
``delay_p99_s`` above ``delay_s`` each command's delay is drawn (seeded) from a log-normal with
that median and 99th percentile; commands act in the order they came (a link is FIFO).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from tactile_servo.core.config import ConfigError, param

__all__ = ["CommandDelayConfig", "DelayedCommands"]

Z99 = 2.3263478740408408  # the standard normal's 99th percentile


@dataclass
class CommandDelayConfig:
    # defaults: the real-time graph's end-to-end latency on the development machine
    # (docs/skin_noise.md, `tactile-servo bench realtime`): median 4.3 ms, 99th percentile 6.0 ms
    delay_s: float = param(0.0043, "median time from the sample a joint command answers (its "
                           "stamp) to when it acts; 0: from the next physics step", unit="s",
                           low=0.0, high=1.0)
    delay_p99_s: float = param(0.0060, "99th percentile of that delay: above delay_s, each "
                               "command's delay is drawn log-normal (seeded); 0: fixed",
                               unit="s", low=0.0, high=5.0)

    def check(self):
        if self.delay_p99_s and self.delay_p99_s < self.delay_s:
            raise ConfigError("delay_p99_s", self.delay_p99_s, f"0 or >= delay_s "
                                                               f"({self.delay_s})")


class DelayedCommands:
    """The commands waiting to act: :meth:`push` on arrival, :meth:`due` before each step."""

    def __init__(self, config: CommandDelayConfig, seed: int):
        self.config = config
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, 0x1A7E]))
        spread = config.delay_p99_s > config.delay_s > 0.0
        self._sigma = math.log(config.delay_p99_s / config.delay_s) / Z99 if spread else 0.0
        self._queue: deque[tuple[float, np.ndarray]] = deque()
        self._last_due = -math.inf

    @property
    def enabled(self) -> bool:
        return self.config.delay_s > 0.0

    def delay(self) -> float:
        """The next command's delay [s]."""
        d = self.config.delay_s
        return d * math.exp(self._sigma * float(self._rng.standard_normal())) if self._sigma \
            else d

    def push(self, stamp_s: float, positions: np.ndarray) -> float:
        """Queue a command stamped ``stamp_s``; returns when it acts."""
        due = max(stamp_s + self.delay(), self._last_due)
        self._last_due = due
        self._queue.append((due, np.array(positions, dtype=float)))
        return due

    def clear(self) -> None:
        """Drop the commands still waiting (a reset of the world: they answered its past)."""
        self._queue.clear()
        self._last_due = -math.inf

    def due(self, t_s: float) -> list[np.ndarray]:
        """The commands that act from the step starting at ``t_s``, oldest first."""
        out = []
        while self._queue and self._queue[0][0] <= t_s + 1e-12:
            out.append(self._queue.popleft()[1])
        return out
