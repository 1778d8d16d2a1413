"""Following every topic of a graph as it appears, as raw CDR (the recorder, the Foxglove bridge)."""
from __future__ import annotations

from typing import Callable

from rclpy.node import Node

from tactile_servo.ros.bag import message_class
from tactile_servo.ros.qos import matching_qos

__all__ = ["subscribe_to_new_topics"]


def subscribe_to_new_topics(node: Node, subscriptions: dict, only: list[str],
                            exclude: list[str], on_topic: Callable[[str, str, list], None],
                            on_message: Callable[[str, bytes], None], verb: str,
                            allow: Callable[[str], bool] | None = None,
                            with_info: bool = False) -> None:
    """Subscribe to every topic that other nodes advertise and ``subscriptions`` (topic ->
    subscription, updated here) does not have yet: those of ``only`` if given, none of
    ``exclude``; raw (the CDR bytes, not deserialised), with a QoS that matches the publishers
    (:func:`~tactile_servo.ros.qos.matching_qos`); ``allow(topic)``, if given, must also say
    yes. ``on_topic(topic, type_name, infos)`` prepares a new topic first; a type that is not
    installed (ImportError, AttributeError, no definition: FileNotFoundError) skips the topic
    with a warning. ``with_info``: ``on_message(topic, data, info)`` with rclpy's message info
    (source and received timestamps; the Jazzy EventsExecutor cannot pass it). ``verb``: for
    the log ("recording", "streaming")."""
    for topic, types in node.get_topic_names_and_types():
        if topic in subscriptions or topic in exclude or (only and topic not in only) or (
                allow is not None and not allow(topic)):
            continue
        infos = [i for i in node.get_publishers_info_by_topic(topic)
                 if i.node_name != node.get_name()]
        if not infos:
            continue
        type_name = types[0]
        try:
            cls = message_class(type_name)
            on_topic(topic, type_name, infos)
        except (ImportError, AttributeError, FileNotFoundError) as exc:
            node.get_logger().warning(f"not {verb} {topic} ({type_name}): {exc}",
                                      throttle_duration_sec=10.0)
            continue
        callback = (lambda data, info, t=topic: on_message(t, data, info)) if with_info else \
            (lambda data, t=topic: on_message(t, data))
        subscriptions[topic] = node.create_subscription(cls, topic, callback,
                                                        matching_qos(infos), raw=True)
        node.get_logger().info(f"{verb} {topic} ({type_name})")
