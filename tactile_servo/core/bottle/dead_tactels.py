"""Tactels that die during a run, found from the frames alone (no ROS)."""
from __future__ import annotations

import numpy as np

from tactile_servo.core.bottle.features import ContactExtractor, FeatureConfig

__all__ = ["DeadTactelMonitor"]


class DeadTactelMonitor:
    """Finds tactels that died during a run (read 0 under load) from the frames alone.

    A live tactel between two loaded neighbours is loaded too (the foam spreads a load over more
    than a pitch, and a contact's profile has one peak), so one that reads 0 while both
    neighbours above and below, or both left and right, read above ``dead_detect_neighbour_n``
    at ``dead_detect_checks`` checks in a row is declared dead (a whole dead row segment under
    a contact line is found by its loaded rows on either side).
    """

    def __init__(self, extractor: ContactExtractor, config: FeatureConfig):
        self.extractor = extractor
        self.config = config
        self._run = np.zeros(extractor.shape, dtype=np.int32)
        self._pad = np.zeros((extractor.shape[0] + 2, extractor.shape[1] + 2), dtype=np.int8)
        self._frames = 0
        self.found: list[tuple[int, int]] = []

    def observe(self, image: np.ndarray) -> np.ndarray:
        """Look at one frame; the (row, col) cells newly declared dead (also set aside). Only
        every ``dead_detect_every``-th frame is checked (the check costs a third of an
        extraction; a tactel dies once)."""
        self._frames += 1
        if (self._frames - 1) % self.config.dead_detect_every:
            return np.zeros((0, 2), dtype=np.intp)
        ex = self.extractor
        loaded = self._pad
        loaded[1:-1, 1:-1] = (image > self.config.dead_detect_neighbour_n) & ex.usable
        between = ((loaded[:-2, 1:-1] & loaded[2:, 1:-1])  # loaded above and below
                   | (loaded[1:-1, :-2] & loaded[1:-1, 2:]))  # or left and right
        suspect = (image <= 0.0) & between.astype(bool) & ex.usable
        self._run = np.where(suspect, self._run + 1, 0)
        cells = np.argwhere(self._run >= self.config.dead_detect_checks)
        if cells.size:
            ex.set_aside(cells)
            self._run[cells[:, 0], cells[:, 1]] = 0
            self.found.extend((int(r), int(c)) for r, c in cells)
        return cells
