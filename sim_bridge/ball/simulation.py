"""The ball world read out by the forearm skin, one call, one scanned frame (no ROS): the
bottle's simulation (:class:`sim_bridge.bottle.simulation.BottleSimulation`: the same skin,
read-out effects, row-by-row scan, faults and command delay) around a
:class:`sim_bridge.ball.world.BallWorld`."""
from __future__ import annotations

from dataclasses import dataclass, field

from sim_bridge.ball.world import BallWorld, BallWorldConfig
from sim_bridge.bottle.simulation import BottleSimulation, BottleSimulationConfig

__all__ = ["BallSimulationConfig", "BallSimulation"]


@dataclass
class BallSimulationConfig(BottleSimulationConfig):
    """The bottle simulation's parameters with the ball's world."""

    world: BallWorldConfig = field(default_factory=BallWorldConfig)


class BallSimulation(BottleSimulation):
    """Steps the ball world ``steps_per_frame`` times per scan and reads one frame out."""

    world_type = BallWorld
