"""The entry-point idiom shared by the nodes (ros2/demos style, EventsExecutor-safe)."""
from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from tactile_servo.core.config import ConfigError

__all__ = ["spin_node"]


def _spin(node: Node, executor) -> None:
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.1)


def spin_node(factory: Callable[[], Node], name: str, args=None,
              loop: Callable[[Node, object], None] = _spin) -> int:
    """Create the node, run ``loop(node, executor)`` (default: spin until shutdown), clean up.

    EventsExecutor: ``spin_once(0)`` costs ~0.1 ms here against ~0.4 ms for the
    SingleThreadedExecutor (shared ros-wheels notes); its ``spin()`` never returns, so loops
    call ``spin_once`` with a timeout. Exit codes: 0 clean, 2 invalid parameters (the message
    names the parameter and its allowed range), 3 timed out waiting for the graph.
    """
    rclpy.init(args=args)
    node = None
    code = 0
    started = False
    try:
        node = factory()
        started = True
        executor = EventsExecutor()
        executor.add_node(node)
        loop(node, executor)
    except ValueError as exc:
        # at start-up: ConfigError and the cores' checks of their configuration; later only a
        # ConfigError is a parameter's fault (e.g. clock.start_when_subscribed), anything else
        # raised while spinning is a bug and is reported as one
        if started and not isinstance(exc, ConfigError):
            raise
        print(f"{name}: invalid parameter: {exc}", file=sys.stderr)
        code = 2
    except TimeoutError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        code = 3
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # SIGINT shuts the context down from rclpy's signal handler, possibly between a loop's
        # rclpy.ok() check and its next publish, which then raises "context is invalid": that
        # is the requested clean stop, anything else is a real error
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code
