"""PyBullet world of paper 000: a 7-DoF arm with a bottle rolling across its skinned forearm.

Headless (``DIRECT``), fixed time step, deterministic for the same inputs. The world knows nothing
about ROS; :class:`sim_bridge.bottle.simulation.BottleSimulation` couples it to the skin emulator
and the node publishes what that produces.

Joints are position controlled the way a servo drive is: the command goes through a first-order
lag (time constant ``tracking_time_constant_s``) with the URDF's velocity limits, and PyBullet's
joint motors track that reference (``POSITION_CONTROL`` with the URDF's effort limits).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pybullet

from sim_bridge.bottle.skin import ContactPatch, patch_from_points
from sim_bridge.physics import new_world
from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.robot import ARM_JOINT_NAMES, arm_urdf_path

__all__ = ["PhysicsConfig", "ArmConfig", "BottleConfig", "DisturbanceConfig", "WorldConfig",
           "ContactTruth", "BottleWorld", "URDF_PATH", "JOINT_NAMES"]

URDF_PATH = arm_urdf_path()
JOINT_NAMES = ARM_JOINT_NAMES
SKIN_LINK = "forearm_skin"
SKINNED_LINK = "forearm_link"


@dataclass
class PhysicsConfig:
    rate_hz: float = param(1200.0, "physics step rate (fixed step); a multiple of the scan rate",
                           unit="Hz", low=1000.0, high=20000.0)
    solver_iterations: int = param(20, "constraint solver iterations per step", low=1, high=1000,
                                   integer=True)
    cone_friction: bool = param(False, "exact friction cone (slower) instead of the pyramid "
                                "approximation; rolling matches (2/3) g sin(alpha) either way")
    gravity_m_s2: float = param(9.81, "gravity magnitude", unit="m/s^2", low=0.0, high=30.0)


@dataclass
class ArmConfig:
    initial_positions_rad: list[float] = param(
        [-0.7, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0],
        "joint positions at start (working posture: forearm level, skin up)", unit="rad",
        low=-math.pi, high=math.pi)
    tracking_time_constant_s: float = param(
        0.03, "first-order lag of each joint drive behind its command", unit="s", low=0.0,
        high=1.0)
    velocity_limit_scale: float = param(1.0, "scale on the URDF joint velocity limits", low=0.01,
                                        high=1.0)
    skin_lateral_friction: float = param(0.8, "friction coefficient of the skin's foam", low=0.0,
                                         high=5.0)

    def check(self):
        if len(self.initial_positions_rad) != len(JOINT_NAMES):
            raise ConfigError("initial_positions_rad", self.initial_positions_rad,
                              f"{len(JOINT_NAMES)} values ({', '.join(JOINT_NAMES)})")


@dataclass
class BottleConfig:
    radius_m: float = param(0.035, "bottle radius", unit="m", low=0.005, high=0.2)
    length_m: float = param(0.20, "bottle length (lies across the forearm)", unit="m", low=0.02,
                            high=1.0)
    mass_kg: float = param(0.5, "bottle mass (solid cylinder)", unit="kg", low=0.01, high=10.0)
    lateral_friction: float = param(0.8, "bottle friction coefficient", low=0.0, high=5.0)
    rolling_friction: float = param(0.0, "rolling friction coefficient", unit="m", low=0.0,
                                    high=0.1)
    initial_position_m: float = param(0.13, "initial contact position c along the forearm",
                                      unit="m", low=0.0, high=1.0)


@dataclass
class DisturbanceConfig:
    """Scheduled pushes on the bottle (paper Fig. 9's manual pushes)."""

    times_s: list[float] = param([], "sim times of the pushes", unit="s", low=0.0)
    impulses_n_s: list[float] = param(
        [], "impulse of each push along the forearm (skin x; + towards the wrist)", unit="N s",
        low=-10.0, high=10.0)

    def check(self):
        if len(self.times_s) != len(self.impulses_n_s):
            raise ConfigError("impulses_n_s", self.impulses_n_s,
                              f"as many values as times_s ({len(self.times_s)})")


@dataclass
class WorldConfig:
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    arm: ArmConfig = field(default_factory=ArmConfig)
    bottle: BottleConfig = field(default_factory=BottleConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)


@dataclass(frozen=True)
class ContactTruth:
    """Ground truth of the bottle relative to the skin (like the paper's motion capture).

    ``position_m`` is the contact line's ``x`` in the skin frame (the paper's ``c``), from the
    bottle's pose: the foot of its axis on the skin plane; ``velocity_m_s`` its rate relative to
    the forearm; ``gap_m`` the bottle surface's height above the skin (0 in contact, large once
    the bottle has fallen).
    ``lateral_velocity_m_s`` is the rate of ``lateral_m``.
    """

    stamp_s: float
    position_m: float
    velocity_m_s: float
    lateral_m: float
    gap_m: float
    lateral_velocity_m_s: float = 0.0


class BottleWorld:
    """The arm, its skinned forearm and a rolling bottle, stepped at a fixed rate.

    The rolling body is made by three methods a world with another body overrides
    (:class:`sim_bridge.ball.world.BallWorld`): :meth:`_make_bottle`, :meth:`_body_orientation`
    and :meth:`_push_world` (a scheduled push in the world frame), with ``body_radius_m``.
    """

    def __init__(self, config: WorldConfig):
        self.config = config
        self.dt = 1.0 / config.physics.rate_hz
        self.time_s = 0.0
        physics = config.physics
        self.sim = p = new_world(self.dt, physics.solver_iterations, physics.gravity_m_s2,
                                 physics.cone_friction)
        self.arm = p.loadURDF(str(URDF_PATH), useFixedBase=True,
                              flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        self._links = {p.getJointInfo(self.arm, j)[12].decode(): j
                       for j in range(p.getNumJoints(self.arm))}
        by_name = {p.getJointInfo(self.arm, j)[1].decode(): j for j in range(p.getNumJoints(self.arm))}
        self.joint_ids = [by_name[n] for n in JOINT_NAMES]
        infos = [p.getJointInfo(self.arm, j) for j in self.joint_ids]
        self.lower = np.array([i[8] for i in infos])
        self.upper = np.array([i[9] for i in infos])
        self.max_effort = np.array([i[10] for i in infos])
        self.max_velocity = np.array([i[11] for i in infos]) * config.arm.velocity_limit_scale
        self.skin_link = self._links[SKIN_LINK]
        self.forearm_link = self._links[SKINNED_LINK]
        p.changeDynamics(self.arm, self.forearm_link,
                         lateralFriction=config.arm.skin_lateral_friction)

        q0 = np.array(config.arm.initial_positions_rad, dtype=float)
        bad = np.nonzero((q0 < self.lower) | (q0 > self.upper))[0]
        if len(bad):
            i = int(bad[0])
            raise ConfigError(f"arm.initial_positions_rad[{i}]", float(q0[i]),
                              f"[{self.lower[i]:g}, {self.upper[i]:g}] rad ({JOINT_NAMES[i]})")
        self._reset_arm()
        self.foam_bounds_m = self._foam_bounds()
        self.body_radius_m = self._body_config().radius_m
        self.bottle = self._make_bottle(self._body_config())
        self._schedule = self._push_schedule()
        self._next_push = 0
        self._pending_impulse: np.ndarray | None = None
        self._lifted: tuple[float, float, float] | None = None  # (c, lateral, height) of a lift

    def _reset_arm(self) -> None:
        q0 = np.array(self.config.arm.initial_positions_rad, dtype=float)
        for j, q in zip(self.joint_ids, q0):
            self.sim.resetJointState(self.arm, j, q, 0.0)
        self.q_cmd: np.ndarray | None = None  # the motors' target
        self.set_joint_command(q0)

    def reset_to_start(self) -> None:
        """The arm at its initial joints, the bottle at its initial position at rest; the
        clock and the push schedule go on."""
        self._reset_arm()
        # a new body, as a fresh world makes it: a body moved back keeps its contact points with
        # the forearm in pybullet (the pair's persistent manifold), and the skin read them for
        # 20 frames and more (5 % more force, the centre of pressure 20 mm across)
        self.sim.removeBody(self.bottle)
        self.bottle = self._make_bottle(self._body_config())
        self._pending_impulse = None
        self._lifted = None

    # -- construction -----------------------------------------------------------------------------
    def _body_config(self):
        """The rolling body's configuration (radius_m, initial position)."""
        return self.config.bottle

    def _push_schedule(self) -> list[tuple[float, float]]:
        """(time, push) pairs in time order, ``push`` as :meth:`_push_world` takes it."""
        return sorted(zip(self.config.disturbance.times_s, self.config.disturbance.impulses_n_s))

    def _push_world(self, push) -> np.ndarray:
        """A scheduled push (N s along the skin's x) as a world-frame impulse."""
        return push * self.skin_axis_world(0)

    def _body_orientation(self, orn_skin) -> tuple:
        """The body's world orientation on a skin of orientation ``orn_skin``: the bottle
        lies across the forearm (a pybullet cylinder's axis is its z, turned to skin y)."""
        across = self.sim.getQuaternionFromEuler([math.pi / 2, 0, 0])
        return self.sim.multiplyTransforms([0, 0, 0], orn_skin, [0, 0, 0], across)[1]

    def _foam_bounds(self) -> tuple[float, float, float, float]:
        """(x_lo, x_hi, y_lo, y_hi) of the forearm's top face in the skin frame, from the URDF."""
        p = self.sim
        shapes = p.getCollisionShapeData(self.arm, self.forearm_link)
        dims, local = np.array(shapes[0][3]), np.array(shapes[0][5])
        # The skin frame sits on the top face, offset from forearm_link only along z.
        skin_offset = np.array(p.getJointInfo(self.arm, self.skin_link)[14])
        lo = local[:2] - dims[:2] / 2 - skin_offset[:2]
        hi = local[:2] + dims[:2] / 2 - skin_offset[:2]
        return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])

    def _make_bottle(self, cfg: BottleConfig) -> int:
        p = self.sim
        shape = p.createCollisionShape(pybullet.GEOM_CYLINDER, radius=cfg.radius_m,
                                       height=cfg.length_m)
        visual = p.createVisualShape(pybullet.GEOM_CYLINDER, radius=cfg.radius_m,
                                     length=cfg.length_m, rgbaColor=[0.2, 0.5, 0.9, 0.8])
        centre, orn = self._bottle_start_pose(cfg)
        body = p.createMultiBody(baseMass=cfg.mass_kg, baseCollisionShapeIndex=shape,
                                 baseVisualShapeIndex=visual, basePosition=centre,
                                 baseOrientation=orn)
        p.changeDynamics(body, -1, lateralFriction=cfg.lateral_friction,
                         rollingFriction=cfg.rolling_friction, spinningFriction=0.0,
                         restitution=0.0)
        return body

    def _start_point(self, cfg) -> tuple[float, float]:
        """(along, across) of the body's start contact in the skin frame [m]."""
        return cfg.initial_position_m, 0.0

    def _bottle_start_pose(self, cfg) -> tuple[list[float], tuple]:
        """World pose of the body resting on the skin at its initial position."""
        p = self.sim
        pos_skin, orn_skin = self.skin_pose()
        rot = np.array(p.getMatrixFromQuaternion(orn_skin)).reshape(3, 3)
        x, y = self._start_point(cfg)
        centre = np.asarray(pos_skin) + rot @ np.array([x, y, cfg.radius_m])
        return centre.tolist(), self._body_orientation(orn_skin)

    # -- state ------------------------------------------------------------------------------------
    def skin_pose(self):
        """World pose (position, quaternion xyzw) of the skin frame."""
        s = self.sim.getLinkState(self.arm, self.skin_link, computeForwardKinematics=1)
        return s[4], s[5]

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured joint positions [rad] and velocities [rad/s], in JOINT_NAMES order."""
        states = self.sim.getJointStates(self.arm, self.joint_ids)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def set_joint_command(self, positions: np.ndarray) -> None:
        """New position command for all joints (the node validates limits; clipped here too).

        The drives are PyBullet's joint motors, set once per command: ``POSITION_CONTROL`` moves
        each joint by ``k (q_cmd - q)`` per step with ``k = dt / tau`` (a first-order lag of time
        constant ``tau``), at most at the joint's velocity limit, with the URDF's effort limit.
        """
        q_cmd = np.clip(np.asarray(positions, dtype=float), self.lower, self.upper)
        if self.q_cmd is not None and np.array_equal(q_cmd, self.q_cmd):
            return  # the motors already hold this target: setting it again changes nothing
        self.q_cmd = q_cmd
        gain = min(1.0, self.dt / max(self.config.arm.tracking_time_constant_s, self.dt))
        for j, q, v, f in zip(self.joint_ids, self.q_cmd, self.max_velocity, self.max_effort):
            self.sim.setJointMotorControl2(self.arm, j, pybullet.POSITION_CONTROL,
                                           targetPosition=float(q), targetVelocity=0.0,
                                           force=float(f), positionGain=gain, velocityGain=1.0,
                                           maxVelocity=float(v))

    def apply_impulse(self, impulse_world: np.ndarray) -> None:
        """Push the bottle at its centre with this impulse [N s] during the next step."""
        impulse = np.asarray(impulse_world, dtype=float)
        self._pending_impulse = impulse if self._pending_impulse is None \
            else self._pending_impulse + impulse

    def lift_bottle(self, height_m: float) -> None:
        """Take the bottle off the skin (a fault): from now until :meth:`put_bottle_back` it is
        held ``height_m`` above where it lay, following the arm, at rest relative to the skin."""
        truth = self.ground_truth()
        self._lifted = (truth.position_m, truth.lateral_m, float(height_m))
        self.hold_bottle()

    def hold_bottle(self, height_m: float | None = None) -> None:
        """Place the lifted bottle at its hold point (call before each physics step)."""
        c, lateral, height = self._lifted
        height = height if height_m is None else height_m
        pos_s, orn_s = self.skin_pose()
        p = self.sim
        rot = np.array(p.getMatrixFromQuaternion(orn_s)).reshape(3, 3)
        centre = np.asarray(pos_s) + rot @ np.array([c, lateral, self.body_radius_m + height])
        p.resetBasePositionAndOrientation(self.bottle, centre.tolist(),
                                          self._body_orientation(orn_s))
        p.resetBaseVelocity(self.bottle, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])

    def put_bottle_back(self) -> None:
        """End of a lift: the bottle is set down where it was lifted, 1 mm above the skin, at
        rest, and falls onto it."""
        self.hold_bottle(0.001)
        self._lifted = None

    def skin_axis_world(self, axis: int = 0) -> np.ndarray:
        _, orn = self.skin_pose()
        return np.array(self.sim.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, axis]

    # -- stepping ---------------------------------------------------------------------------------
    def step(self) -> None:
        """Advance one fixed physics step."""
        p = self.sim
        if self._lifted is not None:
            self.hold_bottle()
        while (self._next_push < len(self._schedule)
               and self._schedule[self._next_push][0] <= self.time_s + 1e-12):
            self.apply_impulse(self._push_world(self._schedule[self._next_push][1]))
            self._next_push += 1
        if self._pending_impulse is not None:
            pos, _ = p.getBasePositionAndOrientation(self.bottle)
            force = self._pending_impulse / self.dt
            p.applyExternalForce(self.bottle, -1, force.tolist(), pos, pybullet.WORLD_FRAME)
            self._pending_impulse = None
        p.stepSimulation()
        self.time_s += self.dt

    # -- sensing ----------------------------------------------------------------------------------
    def contact_patches(self) -> list[ContactPatch]:
        """The bottle's contact with the skinned face, as patches in the skin frame.

        Uses only the simulator's contact points (positions, normals, distances, normal forces),
        never the bottle's pose. Points whose normal is not the skin normal (the forearm's sides)
        and points no longer touching (positive distance) are left out.
        """
        p = self.sim
        points = p.getContactPoints(bodyA=self.bottle, bodyB=self.arm, linkIndexB=self.forearm_link)
        if not points:
            return []
        (px, py, pz), m = self._skin_pose_matrix()
        xy, forces = [], []
        for c in points:  # plain Python: 2-4 points, every contact sample
            nx, ny, nz = c[7]  # normalOnB: from the forearm (B) to the bottle (A)
            if nx * m[2] + ny * m[5] + nz * m[8] <= 0.7:  # not the skin's +z face
                continue
            if c[8] > 0.0:  # separated: a stale manifold point the rolling bottle left behind
                continue
            dx, dy, dz = c[6][0] - px, c[6][1] - py, c[6][2] - pz  # positionOnB
            xy.append((dx * m[0] + dy * m[3] + dz * m[6], dx * m[1] + dy * m[4] + dz * m[7]))
            forces.append(c[9])
        patch = patch_from_points(xy, forces)
        return [patch] if patch is not None else []

    def _skin_pose_matrix(self):
        """Skin frame origin and rotation matrix (row-major 9-tuple) in the world."""
        pos, orn = self.skin_pose()
        return pos, self.sim.getMatrixFromQuaternion(orn)

    def ground_truth(self) -> ContactTruth:
        """The bottle's contact line relative to the skin, from its pose (evaluation only)."""
        p = self.sim
        link = p.getLinkState(self.arm, self.skin_link, computeLinkVelocity=1,
                              computeForwardKinematics=1)
        pos_s, m = link[4], p.getMatrixFromQuaternion(link[5])
        v_s, w_s = link[6], link[7]
        pos_b, _ = p.getBasePositionAndOrientation(self.bottle)
        v_b, _ = p.getBaseVelocity(self.bottle)
        r = [pos_b[i] - pos_s[i] for i in range(3)]
        # bottle velocity relative to the moving skin frame: v_b - v_s - w_s x r
        wxr = (w_s[1] * r[2] - w_s[2] * r[1], w_s[2] * r[0] - w_s[0] * r[2],
               w_s[0] * r[1] - w_s[1] * r[0])
        v = [v_b[i] - v_s[i] - wxr[i] for i in range(3)]

        def along(vec, axis):  # component along the skin frame's column ``axis``
            return vec[0] * m[axis] + vec[1] * m[3 + axis] + vec[2] * m[6 + axis]

        return ContactTruth(self.time_s, along(r, 0), along(v, 0), along(r, 1),
                            along(r, 2) - self.body_radius_m, along(v, 1))

    def close(self) -> None:
        if self.sim is not None:
            self.sim.disconnect()
            self.sim = None
