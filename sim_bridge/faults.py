"""Faults a simulated world injects on a schedule (no ROS): the sensor stops, noise bursts,
tactels dying, the object lifted off and put back.

Every fault is a list of start times (sim time) and one duration per kind, so an experiment file
schedules them like the pushes::

    bottle_sim:
      ros__parameters:
        sim:
          faults:
            skin_pause_at_s: [6.0]        # no frames for skin_pause_s
            noise_burst_at_s: [8.0]       # extra white read-out noise for noise_burst_s
            tactels_die_at_s: [11.0]      # the tactels_die_count most loaded tactels read 0 from then on
            lift_at_s: [16.0]             # the bottle is held lift_height_m above the skin, then put back

:class:`FaultSchedule` answers "which faults are active at t" and reports each start and end
once (:class:`FaultEvent`), which the simulator node publishes on ``/diagnostics`` and logs, so
that every injected fault is visible in the bag.
"""
from __future__ import annotations

from dataclasses import dataclass

from tactile_servo.core.config import ConfigError, param

__all__ = ["FaultConfig", "FaultEvent", "FaultSchedule", "FAULT_KINDS"]

FAULT_KINDS = ("skin_pause", "noise_burst", "tactels_die", "lift")


@dataclass
class FaultConfig:
    skin_pause_at_s: list[float] = param([], "the skin stops sending frames at these times",
                                         unit="s", low=0.0)
    skin_pause_s: float = param(0.1, "how long each pause lasts", unit="s", low=0.0, high=60.0)
    noise_burst_at_s: list[float] = param([], "bursts of extra read-out noise start here",
                                          unit="s", low=0.0)
    noise_burst_s: float = param(0.2, "how long each burst lasts", unit="s", low=0.0, high=60.0)
    noise_burst_counts: float = param(250.0, "std of the burst's white noise per tactel and "
                                      "frame (10x the default read-out noise)", unit="counts",
                                      low=0.0, high=1.0e5)
    tactels_die_at_s: list[float] = param([], "at these times tactels die (read 0 for the rest "
                                          "of the run)", unit="s", low=0.0)
    tactels_die_count: int = param(6, "how many die each time: the most loaded ones (the worst "
                                   "case for the centre of pressure)", low=1, high=100000,
                                   integer=True)
    lift_at_s: list[float] = param([], "the object is lifted off the sensor at these times",
                                   unit="s", low=0.0)
    lift_s: float = param(0.5, "how long it stays lifted; then it is put back where it was "
                          "lifted, at rest", unit="s", low=0.0, high=60.0)
    lift_height_m: float = param(0.03, "height above its resting place while lifted", unit="m",
                                 low=0.001, high=1.0)

    def windows(self, kind: str) -> list[tuple[float, float]]:
        """(start, end) of each fault of ``kind``, in time order (``tactels_die`` has no end)."""
        starts = sorted(getattr(self, f"{kind}_at_s"))
        if kind == "tactels_die":
            return [(t, t) for t in starts]
        duration = {"skin_pause": self.skin_pause_s, "noise_burst": self.noise_burst_s,
                    "lift": self.lift_s}[kind]
        out = [(t, t + duration) for t in starts]
        for (_, end), (start, _) in zip(out, out[1:]):
            if start < end:
                raise ConfigError(f"{kind}_at_s", starts, f"faults of one kind that do not "
                                                          f"overlap (each lasts {duration:g} s)")
        return out


@dataclass(frozen=True)
class FaultEvent:
    """A fault started (``edge`` "start") or ended ("end") at sim time ``time_s``."""

    time_s: float
    kind: str
    edge: str

    def describe(self) -> str:
        return f"{self.kind} {'started' if self.edge == 'start' else 'ended'} at {self.time_s:.4f} s"


class FaultSchedule:
    """Which faults are active; call :meth:`advance` once per physics step, in time order."""

    def __init__(self, config: FaultConfig):
        self.config = config
        self._windows = {kind: config.windows(kind) for kind in FAULT_KINDS}
        self.active: set[str] = set()
        self._next = {kind: 0 for kind in FAULT_KINDS}
        self.events: list[FaultEvent] = []  # every edge so far
        self.deaths_due = 0  # tactel deaths whose time has come, not yet carried out
        self.empty = not any(self._windows.values())  # asked before every physics step

    def advance(self, t: float) -> list[FaultEvent]:
        """Faults starting or ending at or before ``t`` (sim time of the step about to run)."""
        new = []
        for kind, windows in self._windows.items():
            i = self._next[kind]
            if kind in self.active and t >= windows[i - 1][1] - 1e-12:
                self.active.discard(kind)
                new.append(FaultEvent(windows[i - 1][1], kind, "end"))
            if i < len(windows) and t >= windows[i][0] - 1e-12:
                self._next[kind] = i + 1
                new.append(FaultEvent(windows[i][0], kind, "start"))
                if kind == "tactels_die":
                    self.deaths_due += 1
                else:
                    self.active.add(kind)
        self.events.extend(new)
        return new
