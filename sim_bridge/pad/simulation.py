"""Paper 001's world read out by the barometric pad: one call, one pressure frame (no ROS).
Implements :class:`sim_bridge.world.SimWorld`; the ``pad_sim`` node (:mod:`sim_bridge.pad.node`)
and the in-process loop (:func:`tactile_servo.run.in_process.run_pad_loop`) drive it.

The joints are the three stages (``pad_y`` [m], ``pad_z`` [m], ``pad_roll`` [rad]); a frame is
read at the end of each pad period from the contacts between pad and object at that instant
(:class:`sim_bridge.pad.sensor.PadSensor`). The ground truth kept for evaluation is the stages'
measured positions and the total contact force.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from sim_bridge.faults import FaultConfig, FaultSchedule
from sim_bridge.pad.sensor import PadConfig, PadSensor
from sim_bridge.pad.world import PAD_JOINTS, PadWorld, PadWorldConfig
from sim_bridge.world import SimWorld
from tactile_servo.core.config import ConfigError, param

__all__ = ["PadSimulationConfig", "PadFrame", "PadSimulation"]


@dataclass
class PadSimulationConfig:
    seed: int = param(1, "seed of the pad's read-out", low=0, high=2**31 - 1, integer=True)
    world: PadWorldConfig = field(default_factory=PadWorldConfig)
    pad: PadConfig = field(default_factory=PadConfig)


@dataclass(frozen=True)
class PadFrame:
    stamp_s: float  # end of the pad period: when the barometers were read
    image_kpa: np.ndarray  # (rows, cols) float32
    joint_positions: np.ndarray  # (3,) y, z [m], roll [rad] (measured)
    joint_velocities: np.ndarray
    contact_force_n: float  # ground truth, evaluation only
    delivered: bool = True
    events: tuple = ()


class PadSimulation(SimWorld):
    def __init__(self, config: PadSimulationConfig):
        self.config = config
        self.world = PadWorld(config.world)
        self.pad = PadSensor(config.pad, config.seed)
        steps = config.world.physics.rate_hz / config.pad.layout.frame_rate_hz
        self.steps_per_frame = int(round(steps))
        if abs(steps - self.steps_per_frame) > 1e-6 or self.steps_per_frame < 1:
            self.world.close()
            raise ConfigError("pad.layout.frame_rate_hz", config.pad.layout.frame_rate_hz,
                              f"a whole fraction of the physics rate "
                              f"{config.world.physics.rate_hz:g} Hz")
        self.faults = FaultSchedule(FaultConfig())  # none yet for the pad
        self.joint_names = PAD_JOINTS
        self.joint_lower, self.joint_upper = self.world.lower, self.world.upper

    @property
    def time_s(self) -> float:
        return self.world.time_s

    @property
    def frame_period_s(self) -> float:
        return self.steps_per_frame * self.world.dt

    def step_frame(self, before_step: Callable[[float], None] | None = None) -> PadFrame:
        for _ in range(self.steps_per_frame):
            if before_step is not None:
                before_step(self.world.time_s)
            self.world.step()
        contacts = self.world.contacts()
        image = self.pad.read(contacts)
        q, qd = self.world.joint_state()
        return PadFrame(self.world.time_s, image, q, qd, float(contacts.forces_n.sum()))

    def set_joint_command(self, positions: np.ndarray, stamp_s: float | None = None) -> None:
        self.world.set_joint_command(positions)  # no command delay in the pad world yet

    def reset_to_start(self) -> None:
        self.world.reset_to_start()

    def close(self) -> None:
        self.world.close()
