"""The entry-point idiom shared by the nodes (ros2/demos style, EventsExecutor-safe)."""
from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

__all__ = ["spin_node"]


def spin_node(factory: Callable[[], Node], name: str, args=None) -> int:
    """Create the node, spin it until shutdown, clean up. Exit codes: 0 clean, 2 invalid
    parameters (the message names the parameter and its allowed range)."""
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = factory()
        executor = EventsExecutor()  # its spin() never returns: spin_once with a timeout
        executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except ValueError as exc:  # ConfigError and the cores' own checks
        print(f"{name}: invalid parameter: {exc}", file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code
