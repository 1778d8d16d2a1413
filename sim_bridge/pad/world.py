"""The world of paper 001 (no ROS): a 3-DoF robot (y, z, roll about x) pressing a 40-tactel pad
onto an abacus-like object, in PyBullet: the physics and the contacts. The barometric read-out is
:mod:`sim_bridge.pad.sensor`, one frame per call :mod:`sim_bridge.pad.simulation`, the node
:mod:`sim_bridge.pad.node`.

**Objects are parameter files** (``config/objects/*.yaml``, :mod:`tactile_servo.spec.objects`): a
body and a pattern of bumps along y; a user adds an object by writing such a file.

The pad's elastomer is the pad link's contact compliance (``contactStiffness``,
``contactDamping``): pressing deeper gives more force smoothly, as a soft layer does.
:meth:`PadWorld.contacts` returns the contacts between pad and object only, in the pad's
face frame (x across, y along, in metres) with their normal forces and indentations, and the
curvature radii of the bump each one is on (from the object's description: which bump a contact
belongs to is the one whose surface it lies on); the pad model shares each force over the patch
the bump makes in the elastomer and spreads it onto the tactels.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pybullet

from sim_bridge.pad.sensor import PadContacts
from sim_bridge.physics import new_world
from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.robot import PAD_JOINT_NAMES, pad_urdf_path
from tactile_servo.spec.objects import ObjectConfig, load_object

__all__ = ["ObjectConfig", "PadPhysicsConfig", "PadWorldConfig", "PadWorld", "PAD_JOINTS",
           "load_object"]  # the object's description: tactile_servo.spec.objects

PAD_JOINTS = PAD_JOINT_NAMES


@dataclass
class PadPhysicsConfig:
    rate_hz: float = param(1000.0, "physics step rate", unit="Hz", low=100.0, high=10000.0)
    solver_iterations: int = param(50, "constraint solver iterations per step", low=1,
                                   high=1000, integer=True)
    pad_stiffness_n_m: float = param(3000.0, "the elastomer's contact stiffness (force per metre "
                                     "of indentation)", unit="N/m", low=1.0, high=1e7)
    pad_damping_n_s_m: float = param(30.0, "the elastomer's contact damping", unit="N s/m",
                                     low=0.0, high=1e5)
    pad_friction: float = param(0.5, "lateral friction of the pad's face", low=0.0, high=5.0)
    tracking_time_constant_s: float = param(0.02, "each stage follows its command as a first-"
                                            "order lag of this time constant", unit="s",
                                            low=0.0, high=1.0)


@dataclass
class PadWorldConfig:
    object_file: str = param("objects/object1.yaml", "the object (relative: config/)")
    physics: PadPhysicsConfig = field(default_factory=PadPhysicsConfig)
    initial_pose: list[float] = param([0.0, 0.0, 0.0], "start pose (y [m], z [m], roll [rad])")


class PadWorld:
    """The pad robot over one object, stepped at a fixed rate (position-controlled stages)."""

    def __init__(self, config: PadWorldConfig, obj: ObjectConfig | None = None):
        self.config = config
        self.object = obj if obj is not None else load_object(config.object_file)
        self.dt = 1.0 / config.physics.rate_hz
        self.time_s = 0.0
        self.sim = p = new_world(self.dt, config.physics.solver_iterations, 9.81)
        self.robot = p.loadURDF(str(pad_urdf_path()), useFixedBase=True)
        joints = {p.getJointInfo(self.robot, j)[1].decode(): j
                  for j in range(p.getNumJoints(self.robot))}
        links = {p.getJointInfo(self.robot, j)[12].decode(): j
                 for j in range(p.getNumJoints(self.robot))}
        self.joint_ids = [joints[n] for n in PAD_JOINTS]
        infos = [p.getJointInfo(self.robot, j) for j in self.joint_ids]
        self.lower = np.array([i[8] for i in infos])
        self.upper = np.array([i[9] for i in infos])
        self.max_force = np.array([i[10] for i in infos])
        self.max_velocity = np.array([i[11] for i in infos])
        self.pad_link, self.face_link = links["pad"], links["pad_face"]
        phys = config.physics
        p.changeDynamics(self.robot, self.pad_link, contactStiffness=phys.pad_stiffness_n_m,
                         contactDamping=phys.pad_damping_n_s_m, lateralFriction=phys.pad_friction)
        q0 = np.asarray(config.initial_pose, dtype=float)
        if q0.shape != (3,) or np.any(q0 < self.lower) or np.any(q0 > self.upper):
            raise ConfigError("initial_pose", config.initial_pose,
                              f"(y, z, roll) within {self.lower.tolist()} .. {self.upper.tolist()}")
        self.reset_to_start()
        self.body = self._make_object(self.object)
        self.object_offset_y = 0.0  # how far the object has been moved along y (a fault)

    def move_object(self, offset_y_m: float) -> None:
        """Put the object ``offset_y_m`` along y from where it was made (a fault: someone
        knocked it); its bumps' description moves with it."""
        if offset_y_m != self.object_offset_y:
            self.sim.resetBasePositionAndOrientation(self.body, [0.0, offset_y_m, 0.0],
                                                     [0, 0, 0, 1])
            self.object_offset_y = offset_y_m

    def reset_to_start(self) -> None:
        """The stages at their initial pose, at rest (the object stays where it is)."""
        q0 = np.asarray(self.config.initial_pose, dtype=float)
        for j, q in zip(self.joint_ids, q0):
            self.sim.resetJointState(self.robot, j, float(q), 0.0)
        self.q_cmd: np.ndarray | None = None
        self.set_joint_command(q0)

    def _make_object(self, obj: ObjectConfig) -> int:
        p = self.sim
        shapes = [pybullet.GEOM_BOX]
        dims = [dict(halfExtents=[obj.body_width_m / 2, obj.body_length_m / 2,
                                  obj.body_height_m / 2])]
        positions = [[0.0, obj.body_start_y_m + obj.body_length_m / 2, -obj.body_height_m / 2]]
        across = p.getQuaternionFromEuler([0.0, math.pi / 2, 0.0])  # cylinder axis along x
        orientations = [[0, 0, 0, 1]]
        for kind, y, size, height in zip(obj.kinds, obj.positions_y_m, obj.sizes_m,
                                         obj.heights_m):
            if kind == "box":
                shapes.append(pybullet.GEOM_BOX)
                dims.append(dict(halfExtents=[obj.body_width_m / 2, size, height / 2]))
                positions.append([0.0, y, height / 2])
                orientations.append([0, 0, 0, 1])
            else:  # sphere or cylinder, centred so that `height` sticks out above z = 0
                shapes.append(pybullet.GEOM_SPHERE if kind == "sphere" else
                              pybullet.GEOM_CYLINDER)
                dims.append(dict(radius=size, length=obj.body_width_m))
                positions.append([0.0, y, height - size])
                orientations.append(across if kind == "cylinder" else [0, 0, 0, 1])
        shape = p.createCollisionShapeArray(
            shapeTypes=shapes, radii=[d.get("radius", 0.0) for d in dims],
            halfExtents=[d.get("halfExtents", [0, 0, 0]) for d in dims],
            lengths=[d.get("length", 0.0) for d in dims], collisionFramePositions=positions,
            collisionFrameOrientations=orientations)
        body = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape)
        p.changeDynamics(body, -1, lateralFriction=obj.friction)
        return body

    # -- commands and state ----------------------------------------------------------------------
    def set_joint_command(self, positions: np.ndarray) -> None:
        """Position command of the three stages (clipped to the URDF's limits)."""
        q = np.clip(np.asarray(positions, dtype=float), self.lower, self.upper)
        if self.q_cmd is not None and np.array_equal(q, self.q_cmd):
            return
        self.q_cmd = q
        tau = self.config.physics.tracking_time_constant_s
        gain = min(1.0, self.dt / max(tau, self.dt))
        for j, target, force, v in zip(self.joint_ids, q, self.max_force, self.max_velocity):
            self.sim.setJointMotorControl2(self.robot, j, pybullet.POSITION_CONTROL,
                                           targetPosition=float(target), force=float(force),
                                           positionGain=gain, velocityGain=1.0,
                                           maxVelocity=float(v))

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        states = self.sim.getJointStates(self.robot, self.joint_ids)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def step(self) -> None:
        self.sim.stepSimulation()
        self.time_s += self.dt

    def face_pose(self):
        """World pose (position, rotation matrix) of the pad's face frame."""
        s = self.sim.getLinkState(self.robot, self.face_link, computeForwardKinematics=1)
        return np.array(s[4]), np.array(self.sim.getMatrixFromQuaternion(s[5])).reshape(3, 3)

    # a contact within this of a curved bump's surface is on that bump
    ON_SURFACE_M = 5e-4

    def bump_radii(self, point_on_object: np.ndarray) -> tuple[float, float]:
        """Curvature radii (along x, along y) of the object's surface at a contact point (world
        frame): a bead's radius both ways, a disc's (axis along x) along y only, inf for flat
        faces (ridges, the bar)."""
        obj = self.object
        px, py, pz = point_on_object
        py -= self.object_offset_y
        best, radii = self.ON_SURFACE_M, (math.inf, math.inf)
        for kind, y, size, height in zip(obj.kinds, obj.positions_y_m, obj.sizes_m,
                                         obj.heights_m):
            if kind == "box":
                continue
            dz = pz - (height - size)
            r = math.sqrt(px**2 + (py - y)**2 + dz**2) if kind == "sphere" else \
                math.hypot(py - y, dz)
            if abs(r - size) < best:
                best = abs(r - size)
                radii = (size, size) if kind == "sphere" else (math.inf, size)
        return radii

    def contacts(self) -> PadContacts:
        """Contacts of the pad with the object, in the face frame (x, y [m]), with their normal
        forces [N], indentations [m] and the bumps' curvature radii. From the simulator's
        contacts and the object's description."""
        points = self.sim.getContactPoints(bodyA=self.body, bodyB=self.robot,
                                           linkIndexB=self.pad_link)
        origin, R = self.face_pose() if points else (None, None)
        xy, forces, depth, radii = [], [], [], []
        for c in points:
            if c[8] > 0.0 or c[9] <= 0.0:  # separated, or no load
                continue
            local = R.T @ (np.array(c[6]) - origin)  # positionOnB, in the face frame
            xy.append(local[:2])
            forces.append(c[9])
            depth.append(-c[8])
            radii.append(self.bump_radii(np.array(c[5])))
        if not xy:
            return PadContacts.none()
        return PadContacts(np.array(xy), np.array(forces), np.array(depth), np.array(radii))

    def close(self) -> None:
        if self.sim is not None:
            self.sim.disconnect()
            self.sim = None
