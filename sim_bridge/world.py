"""The interface every simulated world implements (no ROS): one call, one sensor frame.

A world owns its physics and its sensor emulation, steps them one sensor frame at a time
(:meth:`SimWorld.step_frame`), takes position commands for its joints and keeps its own
simulation time. The simulator node (:mod:`sim_bridge.sim_node`: clock, lockstep handshake,
joint commands) and the in-process driver (:mod:`tactile_servo.run.in_process`) drive any world
through this interface: the bottle on the forearm
(:class:`sim_bridge.bottle.simulation.BottleSimulation`) and the pad of paper 001
(:class:`sim_bridge.pad.simulation.PadSimulation`). Worlds are headless and seeded.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Callable

import numpy as np

from sim_bridge.faults import FaultSchedule

__all__ = ["SimWorld"]


class SimWorld(ABC):
    faults: FaultSchedule  # injected faults (sim_bridge.faults); an empty schedule for none
    joint_names: tuple[str, ...]
    joint_lower: np.ndarray  # rad
    joint_upper: np.ndarray  # rad

    @property
    @abstractmethod
    def time_s(self) -> float:
        """Simulation time [s]."""

    @property
    @abstractmethod
    def frame_period_s(self) -> float:
        """Time one :meth:`step_frame` advances [s]."""

    @abstractmethod
    def step_frame(self, before_step: Callable[[float], None] | None = None) -> Any:
        """Advance one frame period; the world's frame result (sensor frame, truth, joints).
        ``before_step(t)``, if given, runs before each physics step that starts at sim time
        ``t`` (a real-time clock paces there and takes the commands that arrived)."""

    @abstractmethod
    def set_joint_command(self, positions: np.ndarray, stamp_s: float | None = None) -> None:
        """Position command for every joint (``joint_names`` order), within the limits;
        ``stamp_s``: the sample time it answers (a world with a command delay acts on it that
        long after, :mod:`sim_bridge.command_delay`)."""

    @abstractmethod
    def reset_to_start(self) -> None:
        """Joints, objects and pending commands back to their start state; the clock, the
        sensor's own state (drift, filters) and the fault schedule go on (a reset while a run
        goes on, as a user resets a simulator)."""

    @abstractmethod
    def close(self) -> None:
        """Release the physics engine."""
