"""Each node's state on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), where ROS tools look.

A node keeps one :class:`NodeStatus`: a level and message for its state ("ok", "stale: levelling
the forearm", ...), counters (messages in, per-topic rejections from its
:class:`~tactile_servo.ros.throttle.RejectLog`) and extra values it supplies. It is published
once per wall second and at once whenever the level or message changes, as one status named
``<node>: state`` with ``hardware_id`` the node's name.
"""
from __future__ import annotations

from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from tactile_servo.ros.throttle import RejectLog

__all__ = ["NodeStatus", "key_values", "OK", "WARN", "ERROR", "STATE_SUFFIX"]

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
STATE_SUFFIX = ": state"


def key_values(values: dict[str, object]) -> list[KeyValue]:
    """A status's values as text: floats to 6 significant digits, booleans as true/false."""
    def text(v) -> str:
        if isinstance(v, bool):
            return str(v).lower()
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    return [KeyValue(key=k, value=text(v)) for k, v in values.items()]


class NodeStatus:
    def __init__(self, node: Node, rejects: RejectLog,
                 values: Callable[[], dict[str, object]] | None = None, period_s: float = 1.0):
        self.node = node
        self.rejects = rejects
        self.values = values or (lambda: {})
        self.level = OK
        self.message = "ok"
        self.received: dict[str, int] = {}
        self.pub = node.create_publisher(
            DiagnosticArray, "/diagnostics",
            QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        # wall clock: a node on sim time still reports while the clock stands still
        node.create_timer(period_s, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def count(self, topic: str) -> None:
        """A message arrived on ``topic``."""
        self.received[topic] = self.received.get(topic, 0) + 1

    def set(self, level: int, message: str) -> None:
        """The node's state; a change is published at once."""
        if (level, message) != (self.level, self.message):
            self.level, self.message = level, message
            self.publish()

    def publish(self) -> None:
        values: dict[str, object] = self.rejects.counts()
        for topic, n in sorted(self.received.items()):
            values[f"received.{topic}"] = n
        values.update(self.values())
        status = DiagnosticStatus(name=self.node.get_name() + STATE_SUFFIX,
                                  hardware_id=self.node.get_name(), level=self.level,
                                  message=self.message)
        status.values = key_values(values)
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.node.get_clock().now().to_msg()
        self.pub.publish(array)
