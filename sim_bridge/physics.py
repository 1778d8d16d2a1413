"""What every PyBullet world shares: a headless physics server of its own (no ROS); and the
shared notes' reference scene, which says how fast this machine steps PyBullet right now.
"""
from __future__ import annotations

import contextlib
import ctypes
import math
import os
import statistics
import sys
import time

__all__ = ["connect_direct", "new_world", "reference_steps_per_s"]


@contextlib.contextmanager
def _quiet_c_output():
    """Silence C-level writes to stdout and stderr (file descriptors 1 and 2) for the
    duration."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in saved:
            os.dup2(devnull, fd)
        yield
    finally:
        ctypes.CDLL(None).fflush(None)  # what C buffered meanwhile goes to /dev/null too
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


with _quiet_c_output():  # PyBullet prints its build time on import
    import pybullet
    from pybullet_utils.bullet_client import BulletClient


def connect_direct() -> BulletClient:
    """A DIRECT (headless) physics client of its own, so that several worlds live in one
    process; the C library's "argv[0]=" on connect is kept off stdout."""
    with _quiet_c_output():
        return BulletClient(connection_mode=pybullet.DIRECT)


def new_world(time_step_s: float, solver_iterations: int, gravity_m_s2: float,
              cone_friction: bool | None = None) -> BulletClient:
    """A client of its own (:func:`connect_direct`) set up as the worlds step it: a fixed time
    step, deterministic contact pairs (the same inputs give the same run), gravity along -z;
    ``cone_friction`` None leaves PyBullet's default."""
    p = connect_direct()
    p.setTimeStep(time_step_s)
    options = {} if cone_friction is None else {"enableConeFriction": int(cone_friction)}
    p.setPhysicsEngineParameter(numSolverIterations=solver_iterations,
                                deterministicOverlappingPairs=1, **options)
    p.setGravity(0, 0, -gravity_m_s2)
    return p


def reference_steps_per_s(steps: int = 1000, repeats: int = 5) -> float:
    """PyBullet steps per second of the shared sim notes' reference scene (a box as forearm, a
    cylinder across it, 2 degree tilt, 50 solver iterations, 1/1200 s), measured in this run: how
    fast this machine is right now. The cylinder rolls for about 1.5 s before it leaves the
    box: each repeat is a fresh scene measured over its first ``steps`` steps (median)."""
    rates = []
    for _ in range(repeats):
        p = connect_direct()
        p.setTimeStep(1 / 1200)
        p.setPhysicsEngineParameter(numSolverIterations=50)
        p.setGravity(0, 0, -9.81)
        tilt = p.getQuaternionFromEuler([0, math.radians(2), 0])
        box = p.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.15, 0.04, 0.02])
        p.createMultiBody(0, box, basePosition=[0, 0, 0], baseOrientation=tilt)
        cyl = p.createCollisionShape(pybullet.GEOM_CYLINDER, radius=0.035, height=0.2)
        body = p.createMultiBody(0.5, cyl, basePosition=[0, 0, 0.02 + 0.035 + 0.001],
                                 baseOrientation=p.getQuaternionFromEuler([math.pi / 2, 0, 0]))
        for b in (body, 0):
            p.changeDynamics(b, -1, lateralFriction=0.8)
        for _ in range(100):
            p.stepSimulation()
        assert p.getContactPoints(body), "reference scene: the cylinder must lie on the box"
        start = time.perf_counter()
        for _ in range(steps):
            p.stepSimulation()
        rates.append(steps / (time.perf_counter() - start))
        p.disconnect()
    return statistics.median(rates)
