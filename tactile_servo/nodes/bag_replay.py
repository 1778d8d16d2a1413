"""ROS 2 node ``bag_replay``: publishes a recorded bag's topics again (what ``ros2 bag play`` does).

Any rosbag2 MCAP folder (or ``.mcap`` file) whose message types are installed: every topic is
published with the recorded publishers' QoS (reliable unless one was best effort; latched if
all were), the CDR bytes as recorded, in log-time order, at the recorded timing scaled by
``rate`` or, with ``rate`` 0, as fast as the subscribers take them (after every half queue,
``qos_depth`` / 2 messages, playing waits until every reliable subscriber acknowledged them;
the middleware acknowledges in heartbeat rounds, ~1 s here, so a deeper queue plays faster).
A recorded ``/clock`` is replayed like any topic; ``clock_hz`` > 0 publishes ``/clock`` from
the bag's log time instead (``ros2 bag play --clock``). Topic selection, remapping
(``from:=to``), a start offset and looping; the node exits when the bag has played (unless it
loops).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from tactile_servo.core.config import ConfigError, param
from tactile_servo.ros.bag import BagTopic, bag_topics, message_class, read_messages
from tactile_servo.ros.codecs import to_time
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.playback import playback_schedule
from tactile_servo.ros.qos import qos_from_offered
from tactile_servo.ros.topics import CLOCK, PARAMETER_EVENTS, ROSOUT

__all__ = ["BagReplayNode", "BagReplayParams", "parse_remaps", "run_replay", "main"]

@dataclass
class BagReplayParams:
    bag: str = param("", "the rosbag2 folder (or .mcap file) to play")
    topics: list[str] = param([], "topics to play (empty: every topic whose type is installed)")
    exclude: list[str] = param([ROSOUT, PARAMETER_EVENTS], "topics never played")
    remap: list[str] = param([], "topic remappings, 'from:=to' (recorded name to published)")
    rate: float = param(1.0, "playback speed factor on the recorded timing; 0: as fast as the "
                        "subscribers take the messages", low=0.0, high=1000.0)
    start_offset_s: float = param(0.0, "skip this much of the bag (log time from its first "
                                  "message)", unit="s", low=0.0)
    loop: bool = param(False, "start again from the offset when the bag has played")
    clock_hz: float = param(0.0, "publish /clock from the log time at this rate (0: no; a "
                            "recorded /clock plays as any topic)", unit="Hz", low=0.0,
                            high=10000.0)
    wait_for_subscribers: list[str] = param(
        [], "topics that must each have a subscriber before playing starts (a recorder, the "
        "nodes under test)")
    wait_timeout_s: float = param(30.0, "longest wait for those subscribers (wall clock)",
                                  unit="s", low=0.0, high=3600.0)
    ack_timeout_s: float = param(2.0, "rate 0: longest wait for the readers' acknowledgement",
                                 unit="s", low=0.0, high=600.0)
    qos_depth: int = param(100, "keep-last depth of the publishers (recorded depths are often "
                           "0)", low=1, high=100000, integer=True)

    def check(self):
        if not self.bag:
            raise ConfigError("bag", self.bag, "a rosbag2 folder or .mcap file")
        parse_remaps(self.remap)


def parse_remaps(items: list[str]) -> dict[str, str]:
    """``['from:=to', ...]`` -> {from: to}, names made absolute."""
    out = {}
    for item in items:
        src, sep, dst = item.partition(":=")
        if not sep or not src or not dst:
            raise ConfigError("remap", item, "'from:=to'")
        out["/" + src.lstrip("/")] = "/" + dst.lstrip("/")
    return out


class BagReplayNode(Node):
    def __init__(self, **kwargs):
        super().__init__("bag_replay", **kwargs)
        self.params: BagReplayParams = declare_config(self, BagReplayParams)
        reject_unknown_parameters(self)
        p = self.params
        if not Path(p.bag).exists():
            raise ConfigError("bag", p.bag, "an existing rosbag2 folder or .mcap file")
        self.remaps = parse_remaps(p.remap)
        self.publishers_by_topic = {}
        self.skipped: dict[str, str] = {}
        for topic, info in sorted(bag_topics(p.bag).items()):
            if topic in p.exclude or (p.topics and topic not in p.topics):
                continue
            self._advertise(topic, info)
        if not self.publishers_by_topic:
            raise ConfigError("topics", p.topics, f"topics of {p.bag} with installed types "
                              f"(skipped: {self.skipped})")
        self.clock_pub = (self.create_publisher(Clock, CLOCK, QoSProfile(
            depth=p.qos_depth, reliability=ReliabilityPolicy.RELIABLE))
            if p.clock_hz > 0 else None)
        self.played = 0

    def _advertise(self, topic: str, info: BagTopic) -> None:
        try:
            cls = message_class(info.type)
        except (ImportError, AttributeError) as exc:
            self.skipped[topic] = info.type
            self.get_logger().warning(f"not playing {topic}: type {info.type} not installed "
                                      f"({exc})")
            return
        name = self.remaps.get(topic, topic)
        self.publishers_by_topic[topic] = self.create_publisher(
            cls, name, qos_from_offered(info.qos, self.params.qos_depth))
        self.get_logger().info(f"playing {topic} ({info.type})"
                               + (f" as {name}" if name != topic else ""))

    def wait_for_subscribers(self, executor) -> None:
        deadline = time.monotonic() + self.params.wait_timeout_s
        wanted = ["/" + t.lstrip("/") for t in self.params.wait_for_subscribers]
        while rclpy.ok():
            missing = [t for t in wanted if self.count_subscribers(self.remaps.get(t, t)) == 0]
            if not missing:
                return
            if time.monotonic() > deadline:
                raise TimeoutError(f"no subscriber on {missing} after "
                                   f"{self.params.wait_timeout_s:g} s (wait_for_subscribers)")
            executor.spin_once(timeout_sec=0.01)

    def play(self, executor) -> None:
        """The bag once, from the start offset, on :func:`playback_schedule`'s times."""
        p = self.params
        wall0 = time.perf_counter()
        played = (m for m in read_messages(p.bag, log_time_order=True)
                  if m.topic in self.publishers_by_topic)
        clock_hz = p.clock_hz if self.clock_pub is not None else 0.0
        for due in playback_schedule(played, p.rate, p.start_offset_s, clock_hz):
            if not rclpy.ok():
                return
            self._wait_until(executor, wall0, due.wall_s)
            if due.message is None:
                self.clock_pub.publish(Clock(clock=to_time(due.log_time_ns * 1e-9)))
                continue
            self.publishers_by_topic[due.message.topic].publish(due.message.data)
            self.played += 1
            if p.rate == 0.0 and self.played % max(1, p.qos_depth // 2) == 0:
                self.wait_for_acks()  # no more than half a queue ahead of the readers
            executor.spin_once(timeout_sec=0.0)

    def wait_for_acks(self) -> None:
        """Until every reliable subscriber acknowledged what was published (or the timeout)."""
        for pub in self.publishers_by_topic.values():
            if pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
                pub.wait_for_all_acked(Duration(seconds=self.params.ack_timeout_s))

    def _wait_until(self, executor, wall0: float, wall_s: float | None) -> None:
        """Serve callbacks until ``wall_s`` after ``wall0`` (None: due at once)."""
        if wall_s is None:
            return
        due = wall0 + wall_s
        while rclpy.ok() and (remaining := due - time.perf_counter()) > 0.0:
            executor.spin_once(timeout_sec=min(remaining, 0.05))


def run_replay(node: BagReplayNode, executor) -> None:
    node.wait_for_subscribers(executor)
    start = time.perf_counter()
    while rclpy.ok():
        node.play(executor)
        if not node.params.loop:
            break
    node.wait_for_acks()  # the last messages reach their readers before the node closes
    node.get_logger().info(f"played {node.played} messages on {len(node.publishers_by_topic)} "
                           f"topics in {time.perf_counter() - start:.2f} s")


def main(args=None) -> int:
    # after the last message: what is queued still goes out before the node closes
    return spin_node(BagReplayNode, "bag_replay", args, loop=run_replay)


if __name__ == "__main__":
    sys.exit(main())
