"""ROS 2 node ``ball_sim``: the ball-on-forearm world read out by the emulated skin.

The bottle simulator's node (:mod:`sim_bridge.bottle.node`: the same topics, clock, lockstep
handshake, joint commands and fault injection) around
:class:`sim_bridge.ball.simulation.BallSimulation`. ``sim/contact_truth`` carries the ball's
contact point along (``pose.position.x``) and across (``.y``) the skin and both rates
(``twist.linear.x``, ``.y``); live pushes on ``sim/bottle_impulse`` (the topic of the body on
the forearm) may point any way.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field

from sim_bridge.ball.simulation import BallSimulation, BallSimulationConfig
from sim_bridge.bottle.node import BottleSimNode
from sim_bridge.sim_node import ClockConfig, run_sim_node
from tactile_servo.ros.node_main import spin_node

__all__ = ["BallSimParams", "BallSimNode", "main"]


@dataclass
class BallSimParams:
    clock: ClockConfig = field(default_factory=ClockConfig)
    sim: BallSimulationConfig = field(default_factory=BallSimulationConfig)


class BallSimNode(BottleSimNode):
    node_name = "ball_sim"
    params_type = BallSimParams
    simulation_type = BallSimulation


def main(args=None) -> int:
    return spin_node(BallSimNode, "ball_sim", args, loop=run_sim_node)


if __name__ == "__main__":
    sys.exit(main())
