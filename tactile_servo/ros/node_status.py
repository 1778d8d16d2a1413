"""Each node's state on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), where ROS tools look.

A node keeps one :class:`NodeStatus`: a level and message for its state ("ok", "stale: levelling
the forearm", ...), counters (messages in, per-topic rejections from its
:class:`~tactile_servo.ros.reject_log.RejectLog`, the publishers each of its subscriptions is
matched with), the wall and CPU time its timed callbacks take (:meth:`NodeStatus.timed`: p50,
p99 and max over the last minute at 250 Hz, ``compute.<topic>_*_ms`` and
``compute.<topic>.cpu_*_ms``) and extra values it supplies. It is published once per wall
second, and at once whenever the level or message changes or a subscription is matched with a
publisher (pass :meth:`NodeStatus.matched` to :func:`~tactile_servo.ros.params.subscribe`), as
one status named ``<node>: state`` with ``hardware_id`` the node's name.
"""
from __future__ import annotations

import time
from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from tactile_servo.core.errors import Rejection
from tactile_servo.core.timing import DurationWindow
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import OK, WARN, status_array
from tactile_servo.ros.qos import reliable
from tactile_servo.ros.reject_log import RejectLog

__all__ = ["NodeStatus", "subscription_matches"]


def subscription_matches(node: Node) -> dict[str, int]:
    """``publishers.<topic>``: how many publishers each of the node's subscriptions is matched
    with (not /clock and /parameter_events, which rclpy subscribes to for the node)."""
    return {f"publishers.{s.topic_name}": s.get_publisher_count() for s in node.subscriptions
            if s.topic_name not in (topics.CLOCK, topics.PARAMETER_EVENTS)}


class NodeStatus:
    COMPUTE_WINDOW = 15000  # callbacks the compute percentiles cover

    def __init__(self, node: Node, rejects: RejectLog | None = None,
                 values: Callable[[], dict[str, object]] | None = None, period_s: float = 1.0):
        self.node = node
        self.rejects = rejects or RejectLog(node.get_logger())
        self.values = values or (lambda: {})
        self.level = OK
        self.message = "ok"
        self.received: dict[str, int] = {}
        self.compute: dict[str, DurationWindow] = {}
        self.pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, reliable())
        # wall clock: a node on sim time still reports while the clock stands still
        node.create_timer(period_s, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def count(self, topic: str) -> None:
        """A message arrived on ``topic``."""
        self.received[topic] = self.received.get(topic, 0) + 1

    def timed(self, topic: str, callback: Callable) -> Callable:
        """``callback`` (a subscription's, for ``topic``) with its wall and CPU time measured:
        the node's compute per message, reported as ``compute.<topic>_*_ms`` and
        ``compute.<topic>.cpu_*_ms``."""
        wall = self.compute.setdefault(topic, DurationWindow(self.COMPUTE_WINDOW))
        # CPU time too: the wall time includes being preempted by the other processes
        cpu = self.compute.setdefault(topic + ".cpu", DurationWindow(self.COMPUTE_WINDOW))

        def run(msg):
            start, start_cpu = time.perf_counter(), time.thread_time()
            try:
                return callback(msg)
            finally:
                wall.add(time.perf_counter() - start)
                cpu.add(time.thread_time() - start_cpu)
        return run

    def set(self, level: int, message: str) -> None:
        """The node's state; a change is published at once."""
        if (level, message) != (self.level, self.message):
            self.level, self.message = level, message
            self.publish()

    def reject(self, topic: str, rejection: Rejection, what: str, level: int = WARN) -> None:
        """A message on ``topic`` (a ``what``: "frame", "tilt") was rejected: logged, counted,
        and the node's state says so and what it did instead."""
        self.rejects.reject(topic, rejection)
        self.set(level, f"rejected {what} ({rejection.field}): {rejection.action}")

    def matched(self, *_) -> None:
        """A subscription was matched with a publisher (or lost one): say so at once."""
        self.publish()

    def publish(self) -> None:
        values: dict[str, object] = self.rejects.counts()
        for topic, n in sorted(self.received.items()):
            values[f"received.{topic}"] = n
        values.update(subscription_matches(self.node))
        for topic, window in sorted(self.compute.items()):
            values.update(window.summary(f"compute.{topic}"))
        values.update(self.values())
        name = self.node.get_name()
        self.pub.publish(status_array(self.node.get_clock().now().to_msg(),
                                      name + topics.STATE_SUFFIX, name, self.level,
                                      self.message, values))
