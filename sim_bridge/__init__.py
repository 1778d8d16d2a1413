"""Everything that touches PyBullet: the simulated worlds and their simulator nodes.

Shared: the world interface (:mod:`world`), a PyBullet server (:mod:`physics`), injected faults
(:mod:`faults`), the lockstep command delay (:mod:`command_delay`), the simulator nodes' clock
and handshake (:mod:`sim_node`). Paper 000's bottle on the forearm: :mod:`sim_bridge.bottle`;
paper 001's pad over an object: :mod:`sim_bridge.pad`.
"""
# PyBullet prints its build time when it is first imported: here, quietly, before any world
from sim_bridge import physics  # noqa: E402,F401
