"""``graph_container``: several of the package's nodes in one process and one executor.

What a ROS 2 component container does for C++ components, for these Python nodes: the same node
classes the executables run, created in one process, served by one EventsExecutor, so messages
between them skip the process boundaries (they still go through the middleware). With the
simulator among them, its own loop (lockstep or real time) drives the shared executor and the
process ends when the simulation does.

    graph_container --nodes bottle_sim,tactile_features,pid_controller,forearm_ik \\
        --ros-args --params-file config/experiments/bottle_pid.yaml

With ``--intra-process``, messages between its nodes (all but the simulator) are also handed
over directly, the subscriber's callback called in the publisher's (rclcpp's intra-process
comms; :mod:`tactile_servo.ros.intra_process`): the controller chain answers a frame in one
callback. The middleware still carries every message to the other processes (the recorder).

Parameters come from the ``--params-file`` files (sections by node name, later files win), as
for the separate executables. The experiment runner starts it for ``--layout single-process``.
"""
from __future__ import annotations

import argparse
import sys

from sim_bridge.sim_node import run_sim_node
from tactile_servo.nodes.registry import NODES, node_class
from tactile_servo.ros.intra_process import IntraProcessBus
from tactile_servo.ros.node_main import spin_nodes, spin_until_shutdown
from tactile_servo.spec.arguments import SECONDS_OR_ZERO

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    split = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    parser = argparse.ArgumentParser(prog="graph_container", description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", required=True,
                        help=f"comma-separated node names, of {', '.join(NODES)}")
    parser.add_argument("--simulator", default="",
                        help="the node whose loop drives the process (default: the first "
                             "simulator among --nodes, else plain spinning)")
    parser.add_argument("--drain-s", type=SECONDS_OR_ZERO, default=0.5,
                        help="after the loop ends, serve queued messages this long [s] "
                             "(default 0.5)")
    parser.add_argument("--intra-process", action="store_true",
                        help="hand messages between these nodes (but the simulator's) over "
                             "directly, besides the middleware")
    own = parser.parse_args(argv[1:split])
    names = [n for n in own.nodes.split(",") if n]
    unknown = [n for n in names if n not in NODES]
    if unknown or not names:
        parser.error(f"--nodes: unknown {unknown}; known: {', '.join(NODES)}")
    loop, main_index = spin_until_shutdown, 0
    simulator = own.simulator or next((n for n in names if n.endswith("_sim")), "")
    if simulator:
        if simulator not in names:
            parser.error(f"--simulator {simulator} is not among --nodes")
        loop, main_index = run_sim_node, names.index(simulator)
    classes = [node_class(n) for n in names]

    def link(nodes) -> None:
        # the simulator's loop publishes a frame, then marks it for the answer: an answer
        # within its publish would come before that, so its topics keep the middleware
        chain = [node for node in nodes if node.get_name() != simulator]
        bus = IntraProcessBus(chain)
        for topic, source, target in bus.linked:
            chain[0].get_logger().info(f"intra-process: {topic} from {source} to {target}")

    return spin_nodes(classes, "graph_container", [argv[0], *argv[split:]], loop, main_index,
                      drain_s=own.drain_s, prepare=link if own.intra_process else None,
                      node_names=names)


if __name__ == "__main__":
    sys.exit(main())
