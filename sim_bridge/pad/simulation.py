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

from sim_bridge.faults import FaultConfig, FaultEvent, FaultSchedule
from sim_bridge.pad.sensor import PadConfig, PadSensor
from sim_bridge.pad.world import PAD_JOINTS, PadWorld, PadWorldConfig
from sim_bridge.world import SimWorld
from tactile_servo.core.config import ConfigError, param

__all__ = ["PadFaultConfig", "PadSimulationConfig", "PadFrame", "PadSimulation"]


@dataclass
class PadFaultConfig:
    object_shift_at_s: list[float] = param([], "the object slides along y, starting at these "
                                           "times (someone knocked it)", unit="s", low=0.0)
    object_shift_m: float = param(0.002, "how far each slide moves it along y", unit="m",
                                  low=-0.05, high=0.05)
    object_shift_speed_m_s: float = param(0.02, "how fast it slides", unit="m/s", low=1e-4,
                                          high=10.0)

    def offset_m(self, t_s: float) -> float:
        """The object's offset along y at sim time ``t_s``: every slide begun so far, each
        at its speed until it has moved its distance."""
        duration = abs(self.object_shift_m) / self.object_shift_speed_m_s
        done = [min(max((t_s - t0) / duration, 0.0), 1.0) if duration > 0 else float(t_s >= t0)
                for t0 in self.object_shift_at_s]
        return self.object_shift_m * sum(done)

    def events(self, t0_s: float, t1_s: float) -> list[FaultEvent]:
        """The slides that started or ended in (t0_s, t1_s]."""
        duration = abs(self.object_shift_m) / self.object_shift_speed_m_s
        out = []
        for start in sorted(self.object_shift_at_s):
            for t, edge in ((start, "start"), (start + duration, "end")):
                if t0_s < t <= t1_s:
                    out.append(FaultEvent(t, "object_shift", edge))
        return out


@dataclass
class PadSimulationConfig:
    seed: int = param(1, "seed of the pad's read-out", low=0, high=2**31 - 1, integer=True)
    world: PadWorldConfig = field(default_factory=PadWorldConfig)
    pad: PadConfig = field(default_factory=PadConfig)
    faults: PadFaultConfig = field(default_factory=PadFaultConfig)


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
        self.faults = FaultSchedule(FaultConfig())  # the skin's faults: none for the pad
        self.joint_names = PAD_JOINTS
        self.joint_lower, self.joint_upper = self.world.lower, self.world.upper

    @property
    def time_s(self) -> float:
        return self.world.time_s

    @property
    def frame_period_s(self) -> float:
        return self.steps_per_frame * self.world.dt

    def step_frame(self, before_step: Callable[[float], None] | None = None) -> PadFrame:
        faults = self.config.faults
        t0 = self.world.time_s
        for _ in range(self.steps_per_frame):
            if before_step is not None:
                before_step(self.world.time_s)
            if faults.object_shift_at_s:
                self.world.move_object(faults.offset_m(self.world.time_s))
            self.world.step()
        contacts = self.world.contacts()
        image = self.pad.read(contacts)
        q, qd = self.world.joint_state()
        events = tuple(faults.events(t0, self.world.time_s))
        return PadFrame(self.world.time_s, image, q, qd, float(contacts.forces_n.sum()),
                        events=events)

    def set_joint_command(self, positions: np.ndarray, stamp_s: float | None = None) -> None:
        self.world.set_joint_command(positions)  # no command delay in the pad world yet

    def reset_to_start(self) -> None:
        self.world.reset_to_start()

    def close(self) -> None:
        self.world.close()
