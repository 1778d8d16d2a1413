"""Finding where a taught image lies along y: a scan, for the start and for a recovery. No ROS.

Beyond paper 001 (whose pad starts on the taught image): a pad put down a few millimetres beside
the taught start sees an image the first step's explains poorly, and the image law, linear
about the start, may pull it onto the neighbouring bump (a bead pattern repeats every few
millimetres). So if the first step's NCC is below ``ncc``, the pad scans: along +y to
``range_m`` from where it was put down, back to ``-range_m``, the NCC with the step taken at
every image (y from the servo's own commanded travel), then it goes to the best place and the
image law takes over there. A recovery from a stall scans the same way around where the servo's
travel puts the step it retreated to (first going there), which also finds an object that has
moved. z and roll are held during the scan: the best place is the one whose image the step's
explains best, at the depth and roll the pad has.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from tactile_servo.core.config import param

__all__ = ["StartSearchConfig", "SearchPhase", "StartSearch"]


@dataclass
class StartSearchConfig:
    range_m: float = param(0.0, "how far along y either way the scan goes from where the pad "
                           "was put down (0: no scan, the paper's start)", unit="m", low=0.0,
                           high=0.1)
    retreat_range_m: float = param(0.0, "the same for the scan after a retreat (0: range_m): "
                                   "how far the object may have moved", unit="m", low=0.0,
                                   high=0.1)
    speed_m_s: float = param(0.01, "the scan's speed along y", unit="m/s", low=1e-4, high=1.0)
    ncc: float = param(0.9, "the scan runs only if the first image's NCC with the first step is "
                       "below this", low=-1.0, high=1.0)
    arrive_m: float = param(2e-4, "the scan ends this close to the best place found",
                            unit="m", low=1e-6, high=0.01)


class SearchPhase(enum.Enum):
    IDLE = "IDLE"  # not begun
    GO = "GO"  # going to the scan's centre
    UP = "UP"  # scanning towards +range
    DOWN = "DOWN"  # scanning towards -range
    RETURN = "RETURN"  # going to the best place found
    DONE = "DONE"  # the image law's turn


class StartSearch:
    """The y velocity of the scan, per image: :meth:`velocity_y` returns None once done."""

    def __init__(self, config: StartSearchConfig):
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.phase = SearchPhase.IDLE
        self.origin_y = 0.0
        self.best_y = 0.0
        self.best_ncc = -math.inf
        self.range_m = self.config.range_m  # this scan's
        self.scans = 0  # begun since the reset

    @property
    def done(self) -> bool:
        return self.phase is SearchPhase.DONE

    @property
    def active(self) -> bool:
        return self.phase not in (SearchPhase.IDLE, SearchPhase.DONE)

    def needed(self, ncc: float) -> bool:
        """Whether a start whose image has ``ncc`` with the first step needs the scan."""
        return self.config.range_m > 0 and not (ncc >= self.config.ncc)

    def begin(self, travel_y: float, centre_y: float, retreat: bool = False) -> None:
        """Scan around ``centre_y`` (the servo's travel [m]), going there first from
        ``travel_y``; ``retreat``: after a retreat (its own range)."""
        cfg = self.config
        self.range_m = cfg.retreat_range_m if retreat and cfg.retreat_range_m > 0 else \
            cfg.range_m
        self.origin_y, self.best_ncc, self.best_y = centre_y, -math.inf, centre_y
        self.phase = SearchPhase.UP if abs(centre_y - travel_y) <= self.config.arrive_m \
            else SearchPhase.GO
        self.scans += 1

    def abort(self) -> None:
        self.phase = SearchPhase.DONE

    def velocity_y(self, travel_y: float, ncc: float) -> float | None:
        """The scan's y velocity [m/s] at the servo's travel ``travel_y`` [m] where the image's
        NCC with the step searched for is ``ncc``; None once done (or not begun)."""
        cfg = self.config
        if not self.active:
            return None
        if self.phase is SearchPhase.GO:
            to_go = self.origin_y - travel_y
            if abs(to_go) > cfg.arrive_m:
                return math.copysign(cfg.speed_m_s, to_go)
            self.phase = SearchPhase.UP
        if math.isfinite(ncc) and ncc > self.best_ncc:
            self.best_ncc, self.best_y = ncc, travel_y
        offset = travel_y - self.origin_y
        if self.phase is SearchPhase.UP and offset >= self.range_m:
            self.phase = SearchPhase.DOWN
        if self.phase is SearchPhase.DOWN and offset <= -self.range_m:
            self.phase = SearchPhase.RETURN
        if self.phase is SearchPhase.UP:
            return cfg.speed_m_s
        if self.phase is SearchPhase.DOWN:
            return -cfg.speed_m_s
        to_go = self.best_y - travel_y
        if abs(to_go) <= cfg.arrive_m:
            self.phase = SearchPhase.DONE
            return None
        return math.copysign(cfg.speed_m_s, to_go)
