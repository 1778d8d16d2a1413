"""The bottle world (paper 000): the arm and bottle physics read out by the forearm skin emulator,
one call, one scanned frame (no ROS). Implements :class:`sim_bridge.world.SimWorld`."""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from sim_bridge.bottle.arm_world import JOINT_NAMES, BottleWorld, ContactTruth, WorldConfig
from sim_bridge.bottle.skin import SkinConfig, SkinEmulator, SkinFrame
from sim_bridge.command_delay import CommandDelayConfig, DelayedCommands
from sim_bridge.faults import FaultConfig, FaultEvent, FaultSchedule
from sim_bridge.world import SimWorld
from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.skin_layout import SkinCalibration, SkinLayout
from tactile_servo.paths import resolve_config_path

__all__ = ["SkinFilesConfig", "BottleSimulationConfig", "BottleSimulation", "BottleFrame"]


@dataclass
class SkinFilesConfig:
    layout_file: str = param("skin/forearm_layout.yaml",
                             "tactel layout (relative paths: the package's config/)")
    calibration_file: str = param("skin/forearm_calibration.csv",
                                  "per-tactel calibration (positions, dead tactels)")


@dataclass
class BottleSimulationConfig:
    seed: int = param(1, "seed of the read-out noise and gain mismatch", low=0, high=2**31 - 1,
                      integer=True)
    world: WorldConfig = field(default_factory=WorldConfig)
    skin: SkinConfig = field(default_factory=SkinConfig)
    skin_files: SkinFilesConfig = field(default_factory=SkinFilesConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)
    command_delay: CommandDelayConfig = field(default_factory=CommandDelayConfig)


@dataclass(frozen=True)
class BottleFrame:
    frame: SkinFrame
    truth: ContactTruth  # at the end of the scan (the frame's publication time)
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    delivered: bool = True  # False: a skin pause (fault) swallowed this frame
    events: tuple[FaultEvent, ...] = ()  # faults that started or ended during the frame


class BottleSimulation(SimWorld):
    """Steps physics ``steps_per_frame`` times per scan and reads one frame out.

    Keeps the wall time spent in physics and in the skin model (``physics_time_s``,
    ``skin_time_s``) for the benchmark. ``world_type`` is the physics world (another rolling
    body on the same arm and skin: :class:`sim_bridge.ball.simulation.BallSimulation`).
    """

    world_type = BottleWorld

    def __init__(self, config: BottleSimulationConfig, calibration: SkinCalibration | None = None):
        self.config = config
        if calibration is None:
            layout = SkinLayout.load(resolve_config_path(config.skin_files.layout_file))
            calibration = SkinCalibration.load(
                resolve_config_path(config.skin_files.calibration_file), layout)
        self.calibration = calibration
        try:
            self.world = self.world_type(config.world)
        except ConfigError as exc:
            raise exc.with_prefix("world.") from exc
        try:
            self.skin = SkinEmulator(calibration, config.skin, self.world.dt,
                                     self.world.foam_bounds_m, config.seed)
        except ConfigError as exc:
            self.world.close()
            raise exc.with_prefix("skin.") from exc
        self._check_layout_fits()
        try:
            self.faults = FaultSchedule(config.faults)
        except ConfigError as exc:
            self.world.close()
            raise exc.with_prefix("faults.") from exc
        self.joint_names = JOINT_NAMES
        self.joint_lower, self.joint_upper = self.world.lower, self.world.upper
        self.delayed = DelayedCommands(config.command_delay, config.seed)
        self.physics_time_s = 0.0
        self.skin_time_s = 0.0
        self._last_state = self.skin.contact_forces(self.world.contact_patches())

    def _check_layout_fits(self):
        """Tactel centres must lie on the skinned face, give or take the default 5 mm cell
        (a hand-mounted sheet can overhang an edge by its mounting error)."""
        x_lo, x_hi, y_lo, y_hi = self.world.foam_bounds_m
        xy = self.calibration.xy
        tol = 0.005
        if xy[:, 0].min() < x_lo - tol or xy[:, 0].max() > x_hi + tol \
                or xy[:, 1].min() < y_lo - tol or xy[:, 1].max() > y_hi + tol:
            raise ValueError(f"skin layout '{self.calibration.layout.name}' does not fit on the "
                             f"skinned face {self.world.foam_bounds_m} m")

    @property
    def time_s(self) -> float:
        return self.world.time_s

    @property
    def frame_period_s(self) -> float:
        return self.skin.frame_period_s

    def step_frame(self, before_step: Callable[[float], None] | None = None) -> BottleFrame:
        """Advance one scan period and return the frame scanned during it; ``before_step(t)``
        (if given) is called before each physics step starting at sim time ``t``."""
        samples = self.skin.samples_per_frame
        steps_per_sample = self.skin.steps_per_frame // samples
        states = np.empty((samples + 1, self.skin.n))
        states[0] = self._last_state
        stamp = self.world.time_s
        events: list[FaultEvent] = []
        delivered = True
        for m in range(1, samples + 1):
            for _ in range(steps_per_sample):
                if before_step is not None:
                    before_step(self.world.time_s)
                for q in self.delayed.due(self.world.time_s):
                    self.world.set_joint_command(q)
                if not self.faults.empty:
                    events += self._apply_faults(self.world.time_s)
                    delivered = delivered and "skin_pause" not in self.faults.active
                t0 = time.perf_counter()
                self.world.step()
                self.physics_time_s += time.perf_counter() - t0
            t0 = time.perf_counter()
            patches = self.world.contact_patches()
            t1 = time.perf_counter()
            states[m] = self.skin.contact_forces(patches)
            if self.faults.deaths_due:
                self._kill_most_loaded(states[m])
            self.skin_time_s += time.perf_counter() - t1
            self.physics_time_s += t1 - t0
        t1 = time.perf_counter()
        frame = self.skin.read_frame(stamp, states)
        self.skin_time_s += time.perf_counter() - t1
        self._last_state = states[-1]
        q, qd = self.world.joint_state()
        return BottleFrame(frame, self.world.ground_truth(), q, qd, delivered, tuple(events))

    def _apply_faults(self, t: float) -> list[FaultEvent]:
        """Start and end the scheduled faults due before the physics step at ``t``."""
        cfg = self.config.faults
        events = self.faults.advance(t)
        for event in events:
            if event.kind == "lift":
                if event.edge == "start":
                    self.world.lift_bottle(cfg.lift_height_m)
                else:
                    self.world.put_bottle_back()
        self.skin.burst_noise_counts = (cfg.noise_burst_counts
                                        if "noise_burst" in self.faults.active else 0.0)
        return events

    def _kill_most_loaded(self, forces: np.ndarray) -> None:
        """A tactel death is due: the most loaded live tactels die (none loaded: any live)."""
        count = self.config.faults.tactels_die_count
        alive = np.flatnonzero(~self.skin.dead)
        order = alive[np.argsort(-forces[alive], kind="stable")]
        self.skin.kill_tactels(order[:count])
        self.faults.deaths_due -= 1

    def set_joint_command(self, positions: np.ndarray, stamp_s: float | None = None) -> None:
        if stamp_s is None or not self.delayed.enabled:
            self.world.set_joint_command(positions)
        else:
            self.delayed.push(stamp_s, positions)

    def reset_to_start(self) -> None:
        self.world.reset_to_start()
        self.delayed.clear()
        self._last_state = self.skin.contact_forces(self.world.contact_patches())

    def close(self):
        self.world.close()
