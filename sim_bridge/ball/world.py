"""PyBullet world of the two-dimensional servo: a ball rolling on the skinned forearm of paper
000's arm, along the forearm and across it.

Everything but the rolling body is :class:`sim_bridge.bottle.arm_world.BottleWorld`'s: the arm,
its drives, the skinned face, the contact read-out from the simulator's contact points and the
ground truth from the body's pose. A ball touches the skin in one point, which the skin model
spreads through its foam as it does the bottle's line; the contact is compliant (the foam under
a point load: a rigid contact made the light ball chatter). Pushes have a direction on the
skin.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet

from sim_bridge.bottle.arm_world import ArmConfig, BottleWorld, PhysicsConfig
from tactile_servo.core.config import ConfigError, param

__all__ = ["BallConfig", "BallPushConfig", "BallWorldConfig", "BallWorld"]


@dataclass
class BallConfig:
    radius_m: float = param(0.03, "ball radius", unit="m", low=0.005, high=0.2)
    mass_kg: float = param(0.3, "ball mass (solid sphere)", unit="kg", low=0.01, high=10.0)
    lateral_friction: float = param(0.8, "ball friction coefficient", low=0.0, high=5.0)
    rolling_friction: float = param(0.0, "rolling friction coefficient", unit="m", low=0.0,
                                    high=0.1)
    spinning_friction: float = param(0.0, "spinning (torsional) friction coefficient",
                                     unit="m", low=0.0, high=0.1)
    contact_stiffness_n_m: float = param(
        5000.0, "stiffness of the ball's contact with the foam (0.2 mm under 1 N; 0 = rigid: "
        "the light ball then chatters on a moving forearm, out of contact in 16 % of the "
        "physics steps)", unit="N/m", low=0.0, high=1e7)
    contact_damping_n_s_m: float = param(40.0, "damping of that contact", unit="N s/m", low=0.0,
                                         high=1e5)
    initial_position_m: float = param(0.13, "initial contact position along the forearm (skin "
                                      "x)", unit="m", low=0.0, high=1.0)
    initial_lateral_m: float = param(0.0, "initial contact position across the forearm (skin "
                                     "y)", unit="m", low=-0.1, high=0.1)


@dataclass
class BallPushConfig:
    """Scheduled pushes on the ball, each with its direction on the skin."""

    times_s: list[float] = param([], "sim times of the pushes", unit="s", low=0.0)
    impulses_x_n_s: list[float] = param([], "impulse of each push along the forearm (skin x; + "
                                        "towards the wrist)", unit="N s", low=-10.0, high=10.0)
    impulses_y_n_s: list[float] = param([], "impulse of each push across the forearm (skin y)",
                                        unit="N s", low=-10.0, high=10.0)

    def check(self):
        for name in ("impulses_x_n_s", "impulses_y_n_s"):
            values = getattr(self, name)
            if len(values) != len(self.times_s):
                raise ConfigError(name, values,
                                  f"as many values as times_s ({len(self.times_s)})")


@dataclass
class BallWorldConfig:
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    arm: ArmConfig = field(default_factory=ArmConfig)
    ball: BallConfig = field(default_factory=BallConfig)
    disturbance: BallPushConfig = field(default_factory=BallPushConfig)


class BallWorld(BottleWorld):
    """The arm, its skinned forearm and a ball, stepped at a fixed rate."""

    config: BallWorldConfig

    def _body_config(self) -> BallConfig:
        return self.config.ball

    def _push_schedule(self) -> list[tuple[float, tuple[float, float]]]:
        d = self.config.disturbance
        return sorted(zip(d.times_s, zip(d.impulses_x_n_s, d.impulses_y_n_s)))

    def _push_world(self, push) -> np.ndarray:
        return push[0] * self.skin_axis_world(0) + push[1] * self.skin_axis_world(1)

    def _body_orientation(self, orn_skin) -> tuple:
        return tuple(orn_skin)  # a sphere looks the same either way

    def _start_point(self, cfg: BallConfig) -> tuple[float, float]:
        return cfg.initial_position_m, cfg.initial_lateral_m

    def _make_bottle(self, cfg: BallConfig) -> int:
        p = self.sim
        shape = p.createCollisionShape(pybullet.GEOM_SPHERE, radius=cfg.radius_m)
        visual = p.createVisualShape(pybullet.GEOM_SPHERE, radius=cfg.radius_m,
                                     rgbaColor=[0.9, 0.4, 0.2, 0.9])
        centre, orn = self._bottle_start_pose(cfg)
        body = p.createMultiBody(baseMass=cfg.mass_kg, baseCollisionShapeIndex=shape,
                                 baseVisualShapeIndex=visual, basePosition=centre,
                                 baseOrientation=orn)
        p.changeDynamics(body, -1, lateralFriction=cfg.lateral_friction,
                         rollingFriction=cfg.rolling_friction,
                         spinningFriction=cfg.spinning_friction, restitution=0.0)
        if cfg.contact_stiffness_n_m > 0.0:  # the foam's compliance under a point load
            p.changeDynamics(body, -1, contactStiffness=cfg.contact_stiffness_n_m,
                             contactDamping=cfg.contact_damping_n_s_m)
        return body
