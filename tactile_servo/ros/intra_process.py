"""Intra-process delivery between nodes of one process: what rclcpp's intra-process comms do, for
rclpy, which has none.

In a container (``graph_container``) every message between two of its nodes still goes through
the middleware: serialised, handed to DDS, woken up for, taken and deserialised by the
executor, one hop each. :class:`IntraProcessBus` links each publisher with the subscriptions of
the other nodes in the process on its topic (same type, not raw): the subscribers' callbacks are
called at once with the same message object, in the publisher's thread, and then the message
goes to the middleware (so that the recorder and any other process still get it). The
controller chain then answers a frame in one callback: features -> controller -> IK, the joint
command out before the copies for the recorder (a middleware publish costs 0.1-0.3 ms here).

The middleware's own copy still reaches those subscriptions later; it is dropped, recognised by
its header stamp among the last stamps delivered directly on that topic. So only stamped types
(a ``header``) are linked, and a subscription still receives, through the middleware, what
publishers in other processes send it. Callbacks must not keep the message object (the
publisher may reuse it); the nodes here convert it at once.
"""
from __future__ import annotations

from collections import deque

from rclpy.node import Node

__all__ = ["IntraProcessBus"]


class IntraProcessBus:
    """Links the publishers and subscriptions of ``nodes`` (see the module); ``linked``: the
    (topic, publishing node, subscribing node) links made."""

    RECENT = 64  # stamps remembered per subscription to drop the middleware's copies

    def __init__(self, nodes: list[Node]):
        self.linked: list[tuple[str, str, str]] = []
        self.dropped = 0  # middleware copies dropped
        for publisher_node in nodes:
            for pub in publisher_node.publishers:
                if not hasattr(pub.msg_type, "_fields_and_field_types") or \
                        "header" not in pub.msg_type.get_fields_and_field_types():
                    continue
                local = [(node, sub) for node in nodes if node is not publisher_node
                         for sub in node.subscriptions
                         if sub.topic_name == pub.topic_name and sub.msg_type is pub.msg_type
                         and not sub.raw]
                if local:
                    self._link(pub, [self._filter(sub) for _, sub in local])
                    self.linked += [(pub.topic_name, publisher_node.get_name(), n.get_name())
                                    for n, _ in local]

    def _filter(self, sub):
        """The subscription's callback for direct calls; its middleware callback now drops what
        was delivered directly."""
        direct = sub.callback
        recent: deque = deque(maxlen=self.RECENT)

        def from_middleware(msg):
            stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            if stamp in recent:
                recent.remove(stamp)
                self.dropped += 1
                return None
            return direct(msg)

        def deliver(msg):
            recent.append((msg.header.stamp.sec, msg.header.stamp.nanosec))
            return direct(msg)

        sub.callback = from_middleware
        return deliver

    @staticmethod
    def _link(pub, deliveries: list) -> None:
        publish = pub.publish

        def publish_and_deliver(msg):
            for deliver in deliveries:
                deliver(msg)
            publish(msg)

        pub.publish = publish_and_deliver
