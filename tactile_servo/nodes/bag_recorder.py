"""ROS 2 node ``bag_recorder``: every topic of the graph, as serialized messages, into an MCAP bag.

Discovers topics every ``discovery_period_s`` (wall clock), subscribes to each with ``raw=True``
(no deserialization: the CDR bytes go to disk as received) and a QoS that matches its publishers
(best effort if any publisher is; transient local if all are, so latched topics arrive), and
writes them with tactile_servo.ros.bag.BagWriter: a rosbag2 folder (``bag_0.mcap`` +
``metadata.yaml``). Log times come from the node's clock (sim time with ``use_sim_time``); with
``publish_times`` each message's MCAP publish time is when its writer sent it (the DDS source
timestamp, system clock, as rosbag2 records it), from which the graph's latency per hop is read
(``tactile-servo bench hops``).
A chunk is flushed at least every ``flush_period_s``, so a SIGKILL loses at most that much.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from tactile_servo.core.config import ConfigError, param
from tactile_servo.ros.bag import BagWriter
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.qos import offered_qos_profiles, type_hash
from tactile_servo.ros.topic_discovery import subscribe_to_new_topics
from tactile_servo.ros.topics import PARAMETER_EVENTS, ROSOUT


@dataclass
class BagRecorderParams:
    output_dir: str = param("", "the bag folder to create (must not hold a bag yet)")
    topics: list[str] = param([], "topics to record (empty: every topic discovered)")
    exclude: list[str] = param([ROSOUT, PARAMETER_EVENTS], "topics never recorded")
    discovery_period_s: float = param(0.2, "how often to look for new topics (wall clock)",
                                      unit="s", low=0.01, high=60.0)
    flush_period_s: float = param(1.0, "longest time between flushes to disk (wall clock)",
                                  unit="s", low=0.01, high=60.0)
    publish_times: bool = param(
        False, "write when each message was sent (its source timestamp) as its publish time; "
        "the recorder then spins a single-threaded executor (the Jazzy EventsExecutor cannot "
        "pass message info), which costs it more CPU")

    def check(self):
        if not self.output_dir:
            raise ConfigError("output_dir", self.output_dir, "a folder path")


class BagRecorderNode(Node):
    def executor_class(self) -> type:
        """The executor this node needs (tactile_servo.ros.node_main)."""
        return SingleThreadedExecutor if self.params.publish_times else EventsExecutor

    def __init__(self, **kwargs):
        super().__init__("bag_recorder", **kwargs)
        self.params: BagRecorderParams = declare_config(self, BagRecorderParams)
        reject_unknown_parameters(self)
        try:
            self.writer = BagWriter(Path(self.params.output_dir), self.params.flush_period_s)
        except (FileExistsError, OSError) as exc:
            raise ConfigError("output_dir", self.params.output_dir, f"a new bag folder ({exc})")
        self.subscriptions_by_topic = {}
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.params.discovery_period_s, self.discover, clock=wall)
        self.create_timer(self.params.flush_period_s, self.writer.flush, clock=wall)
        self.discover()
        self.get_logger().info(f"recording to {self.params.output_dir}")

    def discover(self) -> None:
        subscribe_to_new_topics(self, self.subscriptions_by_topic, self.params.topics,
                                self.params.exclude, self.add_topic, self.on_message,
                                "recording", with_info=self.params.publish_times)

    def add_topic(self, topic: str, type_name: str, infos: list) -> None:
        self.writer.add_topic(topic, type_name, offered_qos_profiles(infos), type_hash(infos))

    def on_message(self, topic: str, data: bytes, info: dict | None = None) -> None:
        self.writer.write(topic, data, self.get_clock().now().nanoseconds,
                          info["source_timestamp"] if info else None)

    def messages_handled(self) -> int:
        """Messages written so far: the drain on stop serves until this stands still."""
        return sum(t.count for t in self.writer.topics.values())

    def close(self) -> None:
        self.writer.close()
        counts = {t: v.count for t, v in self.writer.topics.items()}
        self.get_logger().info(f"bag closed: {sum(counts.values())} messages on "
                               f"{len(counts)} topics")


def main(args=None) -> int:
    # on SIGINT, what is already queued is still written, until nothing came for 0.3 s (the
    # simulator's last messages go out as it stops, just before the runner stops the recorder;
    # at normal priority beside a loaded machine it may be a second behind)
    return spin_node(BagRecorderNode, "bag_recorder", args, drain_on_stop_s=0.3)


if __name__ == "__main__":
    sys.exit(main())
