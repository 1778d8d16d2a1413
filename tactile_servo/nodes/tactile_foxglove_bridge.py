"""ROS 2 node ``tactile_foxglove_bridge``: the graph's topics, live, over Foxglove's WebSocket.

What the official ``foxglove_bridge`` package (not installable here) does, under a name of its
own so that both can be installed, with the ``foxglove-sdk`` server and the official node's
parameter names where they mean the same (``address``, ``port``, ``topic_whitelist``: regular
expressions a topic must match whole): every topic discovered (``discovery_period_s``, wall
clock) that is whitelisted and not in ``exclude`` is advertised as a channel with
``cdr`` encoding and its ``ros2msg`` schema (the full definition, as in a bag), and the CDR
bytes of each message go to the subscribed clients as received (no deserialisation), at most
``max_rate_hz`` per topic (a latched topic's one message always passes). Foxglove
connects to ``ws://<address>:<port>``. The server listens on 127.0.0.1 unless ``address`` says
otherwise (the official node's default is 0.0.0.0): the graph is not exposed to the network by
default.

``/tf``: with ``tf_from_joint_states`` and no ROS publisher of ``/tf`` discovered (tf2_msgs is
not installable from PyPI), the bridge computes the transforms from ``joint_states`` itself
(pinocchio forward kinematics on the installed URDF, tactile_servo.core.robot_frames) and
streams them as ``tf2_msgs/msg/TFMessage`` (the moving joints on ``/tf``, the fixed ones on
``/tf_static``, sent again once per second since the server latches nothing), so Foxglove's 3-D
panel places the robot, the skin's pressure cloud and the markers.
"""
from __future__ import annotations

import re
import sys
from dataclasses import dataclass

import foxglove
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.robot import urdf_path
from tactile_servo.core.robot_frames import RobotFrames
from tactile_servo.ros.bag import message_definition
from tactile_servo.ros.codecs import TF_TYPE, from_time, tf_definition, tf_message_cdr
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.topic_discovery import subscribe_to_new_topics
from tactile_servo.ros.topics import (JOINT_STATES, PARAMETER_EVENTS, ROSOUT, TF, TF_STATIC,
                                      absolute)

__all__ = ["FoxgloveBridgeNode", "FoxgloveBridgeParams", "main"]


@dataclass
class FoxgloveBridgeParams:
    address: str = param("127.0.0.1", "address the WebSocket server listens on (localhost "
                         "only; 0.0.0.0 would expose the graph to the network)")
    port: int = param(8765, "its port (0: a free one, logged)", low=0, high=65535,
                      integer=True)
    topic_whitelist: list[str] = param([".*"], "regular expressions: a topic is streamed if it "
                                       "matches one whole (as the official bridge's)")
    exclude: list[str] = param([ROSOUT, PARAMETER_EVENTS], "topics never streamed")
    discovery_period_s: float = param(0.5, "how often to look for new topics (wall clock)",
                                      unit="s", low=0.01, high=60.0)
    max_rate_hz: float = param(60.0, "at most this many messages per second and topic go to "
                               "the clients (wall clock; 0: every message): a view needs no "
                               "250 Hz, and the graph shares the cores", unit="Hz", low=0.0,
                               high=100000.0)
    tf_from_joint_states: bool = param(True, "stream /tf computed from joint_states when no "
                                       "node publishes /tf")
    urdf_file: str = param("trx_arm.urdf", "the robot's URDF for that (package urdf folder, "
                           "or an absolute path)")
    joint_states_topic: str = param(absolute(JOINT_STATES), "the joint states for /tf")

    def check(self):
        if not self.address:
            raise ConfigError("address", self.address, "an address, e.g. 127.0.0.1")
        for pattern in self.topic_whitelist:
            try:
                re.compile(pattern)
            except re.error as exc:
                raise ConfigError("topic_whitelist", pattern, f"regular expressions ({exc})")

    def streams(self, topic: str) -> bool:
        return any(re.fullmatch(p, topic) for p in self.topic_whitelist)


class FoxgloveBridgeNode(Node):
    def __init__(self, **kwargs):
        super().__init__("tactile_foxglove_bridge", **kwargs)
        self.params: FoxgloveBridgeParams = declare_config(self, FoxgloveBridgeParams)
        reject_unknown_parameters(self)
        p = self.params
        self.foxglove_context = foxglove.Context()  # this node's channels only
        try:
            self.server = foxglove.start_server(name="tactile_servo", host=p.address, port=p.port,
                                                context=self.foxglove_context)
        except Exception as exc:  # the SDK raises its own error types for a busy port
            raise ConfigError("port", p.port, f"a free port on {p.address} ({exc})") from exc
        self.port = self.server.port
        self.channels: dict[str, foxglove.Channel] = {}
        self.subscriptions_by_topic = {}
        self.frames = None
        self.last_sent: dict[str, int] = {}  # topic -> steady-clock ns of its last message out
        self.min_gap_ns = int(1e9 / p.max_rate_hz) if p.max_rate_hz > 0 else 0
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        if p.tf_from_joint_states:
            self.frames = RobotFrames(urdf_path(p.urdf_file))
        self.computing_tf = False  # /tf from the joint states (no node publishes /tf)
        self.static_sent_ns = -(10 ** 18)  # when /tf_static last went out
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p.discovery_period_s, self.discover, clock=wall)
        self.discover()
        self.get_logger().info(f"Foxglove WebSocket server on ws://{p.address}:{self.port}")

    def _channel(self, topic: str, type_name: str, definition: str) -> foxglove.Channel:
        return foxglove.Channel(topic, message_encoding="cdr", context=self.foxglove_context,
                                schema=foxglove.Schema(name=type_name, encoding="ros2msg",
                                                       data=definition.encode()))

    def discover(self) -> None:
        p = self.params
        subscribe_to_new_topics(self, self.subscriptions_by_topic, [], p.exclude,
                                self.add_channel, self.on_message, "streaming", p.streams)
        # a node's /tf, once discovered, is streamed as it is and replaces the computed one
        self.computing_tf = self.frames is not None and TF not in self.subscriptions_by_topic
        if self.computing_tf and TF not in self.channels:
            self.channels[TF] = self._channel(TF, TF_TYPE, tf_definition())
            self.channels[TF_STATIC] = self._channel(TF_STATIC, TF_TYPE, tf_definition())
            self.get_logger().info(f"streaming {TF} and {TF_STATIC} from "
                                   f"{p.joint_states_topic}")

    def add_channel(self, topic: str, type_name: str, infos: list) -> None:
        self.channels[topic] = self._channel(topic, type_name, message_definition(type_name))

    def on_message(self, topic: str, data: bytes) -> None:
        steady = self.steady.now().nanoseconds
        if steady - self.last_sent.get(topic, -self.min_gap_ns) < self.min_gap_ns:
            return  # over max_rate_hz: this one is not shown
        self.last_sent[topic] = steady
        now = self.get_clock().now().nanoseconds
        self.channels[topic].log(data, log_time=now)
        if topic == self.params.joint_states_topic and self.computing_tf:
            self._send_tf(data, now)

    def _send_tf(self, data: bytes, now: int) -> None:
        msg = deserialize_message(data, JointState)
        try:
            transforms = self.frames.moving_transforms(list(msg.name), list(msg.position))
        except KeyError as exc:
            self.get_logger().warning(f"{self.params.joint_states_topic}: joint {exc} is not in "
                                      f"{self.params.urdf_file}", throttle_duration_sec=5.0)
            return
        stamp = from_time(msg.header.stamp)
        self.channels[TF].log(tf_message_cdr(stamp, transforms), log_time=now)
        # the server keeps no latched message for a client that comes later: the fixed joints
        # again once per second
        if now - self.static_sent_ns >= 1_000_000_000:
            self.channels[TF_STATIC].log(tf_message_cdr(stamp, self.frames.static_transforms()),
                                         log_time=now)
            self.static_sent_ns = now

    def close(self) -> None:
        self.server.stop()


def main(args=None) -> int:
    return spin_node(FoxgloveBridgeNode, "tactile_foxglove_bridge", args)


if __name__ == "__main__":
    sys.exit(main())
