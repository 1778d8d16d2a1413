"""Frame -> y = [c, c_dot] (paper 000, eq. 3): what the ``tactile_features`` node runs, and the
in-process driver with it (no ROS). With ``dimensions = 2`` (beyond the paper: the ball) the
same in two coordinates, eq. (1)-(3) along and across the skin: the lateral centre of pressure
gets its own velocity estimator, with the same filter.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from tactile_servo.core.bottle.dead_tactels import DeadTactelMonitor
from tactile_servo.core.bottle.features import ContactExtractor, TactileFeatures
from tactile_servo.core.bottle.velocity import VelocityEstimator, VelocityFilterConfig
from tactile_servo.core.errors import InputError, Rejection

__all__ = ["FeatureHealth", "FeaturePipeline", "FeatureAnswer", "FRAME_SKIPPED"]

FRAME_SKIPPED = "frame skipped"  # a rejected frame: no features are published for it


@dataclass
class FeatureHealth:
    """What the features saw so far (the node's /diagnostics values and state)."""

    frames: int = 0
    contact_frames: int = 0
    noisy_frames: int = 0  # more stray tactels than max_stray_tactels
    dead_tactels_found: int = 0  # by the DeadTactelMonitor
    last_noisy: bool = False
    last_contact: bool = False

    def frame(self, f: TactileFeatures, max_stray: int) -> None:
        self.frames += 1
        self.contact_frames += f.in_contact
        self.last_noisy = f.stray_tactels > max_stray
        self.noisy_frames += self.last_noisy
        self.last_contact = f.in_contact

    def as_dict(self) -> dict[str, int]:
        return {"frames": self.frames, "contact_frames": self.contact_frames,
                "noisy_frames": self.noisy_frames, "dead_tactels_found": self.dead_tactels_found}

    def state(self) -> tuple[bool, str]:
        """(degraded, message) after the last frame."""
        if self.last_noisy:
            return True, "noisy frame: many tactels loaded outside the contact"
        if self.dead_tactels_found:
            return True, f"{self.dead_tactels_found} tactels found dead at run time"
        return (False, "contact") if self.last_contact else (False, "no contact")


class FeaturePipeline:
    """Frame -> :class:`TactileFeatures`: extraction, eq. (1), then the velocity, eq. (2), with
    the velocity reset on a lost contact. The features node and the in-process loop both run it.
    """

    def __init__(self, extractor: ContactExtractor, velocity: VelocityFilterConfig,
                 dimensions: int = 1):
        self.extractor = extractor
        self.dimensions = dimensions
        self.velocity = VelocityEstimator(velocity)
        self.lateral_velocity = VelocityEstimator(velocity) if dimensions == 2 else None
        self.dead_monitor = (DeadTactelMonitor(extractor, extractor.config)
                             if extractor.config.dead_detect_checks > 0 else None)
        self.health = FeatureHealth()
        self.reset()

    def reset(self) -> None:
        self.velocity.reset()
        if self.lateral_velocity is not None:
            self.lateral_velocity.reset()
        self._held_position = 0.0
        self._held_lateral = 0.0

    def update(self, stamp_s: float, image: np.ndarray) -> TactileFeatures:
        """Features of one frame (rows x cols, N per tactel); FrameError on a bad frame."""
        f = self.extractor.extract(stamp_s, image)
        if self.dead_monitor is not None:
            self.health.dead_tactels_found += len(self.dead_monitor.observe(np.asarray(image)))
        self.health.frame(f, self.extractor.config.max_stray_tactels)
        lateral = self.lateral_velocity
        if f.in_contact:
            c_dot = self.velocity.update(f.stamp_s, f.position_m)
            self._held_position = f.position_m
            if lateral is None:
                return replace(f, velocity_m_s=c_dot)
            self._held_lateral = f.lateral_m
            return replace(f, velocity_m_s=c_dot,
                           lateral_velocity_m_s=lateral.update(f.stamp_s, f.lateral_m))
        self.velocity.reset()
        if lateral is None:
            return replace(f, position_m=self._held_position, lateral_m=0.0)
        lateral.reset()
        return replace(f, position_m=self._held_position, lateral_m=self._held_lateral)

    def answer(self, stamp_s: float, image: np.ndarray) -> FeatureAnswer:
        """The node's rule for one frame: its features, or for a frame that cannot be used
        (non-finite tactels, wrong shape, a stamp that does not increase) none, with the
        rejection (nothing is published for it)."""
        try:
            return FeatureAnswer(self.update(stamp_s, image))
        except InputError as exc:
            return FeatureAnswer(None, Rejection(exc, FRAME_SKIPPED))


@dataclass(frozen=True)
class FeatureAnswer:
    features: TactileFeatures | None  # None: the frame was rejected
    rejected: Rejection | None = None
