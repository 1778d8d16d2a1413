"""The experiment runner's own node: graph queries and a progress bar on the simulator's
/diagnostics (once per wall second: following /clock would add a 300 Hz reader to the graph)."""
from __future__ import annotations

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from tqdm import tqdm

from tactile_servo.ros import topics
from tactile_servo.ros.codecs import WARN, from_time, status_array, status_values
from tactile_servo.ros.qos import latched, reliable

__all__ = ["GraphWatch"]


class GraphWatch:
    def __init__(self):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = Node(topics.RUNNER, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.bar: tqdm | None = None
        self.sim_time = 0.0
        self.final_loop_seen = False  # the simulator's last loop status (after its loop)

    def spin(self, timeout_s: float = 0.01) -> bool:
        """Serve callbacks; False, so it can sit in a polling predicate."""
        self.executor.spin_once(timeout_sec=timeout_s)
        return False

    def publish_description(self, text: str) -> None:
        """The run's description (YAML), latched: the recorder gets it whenever it subscribes."""
        self._description_pub = self.node.create_publisher(String, topics.DESCRIPTION, latched())
        self._description_pub.publish(String(data=text))

    def connected(self, topic: str, publishers: int, subscribers: int) -> bool:
        name = topic if topic.startswith("/") else "/" + topic
        return (self.node.count_publishers(name) >= publishers
                and self.node.count_subscribers(name) >= subscribers)

    def unrecorded(self, recorder: str, only: list[str], exclude: list[str]) -> list[str]:
        """Advertised topics (those in ``only`` if given, none of ``exclude``) that node
        ``recorder`` does not subscribe to yet: the runner starts the simulator once this is
        empty, so that a short run's first messages are in the bag."""
        missing = []
        for topic, _ in self.node.get_topic_names_and_types():
            if topic in exclude or (only and topic not in only):
                continue
            if topic != topics.DESCRIPTION and not [
                    i for i in self.node.get_publishers_info_by_topic(topic)
                    if i.node_name != self.node.get_name()]:
                continue  # only this runner's own topics, but its description: nothing to wait for
            if not any(i.node_name == recorder
                       for i in self.node.get_subscriptions_info_by_topic(topic)):
                missing.append(topic)
        return missing

    def describe(self, edges: dict) -> str:
        return ", ".join(f"{t}: {self.node.count_publishers('/' + t)} publishers, "
                         f"{self.node.count_subscribers('/' + t)} subscribers" for t in edges)

    def follow_clock(self, duration_s: float, show: bool = True) -> None:
        """Follow the simulator's sim time (its loop status on /diagnostics)."""
        if show:
            self.bar = tqdm(total=round(duration_s, 3), unit="sim s", desc="experiment",
                            bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} sim s [{elapsed}<{remaining}]")
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics,
                                      reliable(10))

    def watch_clock(self) -> None:
        """Follow /clock exactly (for faults timed in sim time), not only once a second."""
        self.node.create_subscription(Clock, topics.CLOCK, self._on_clock, reliable(10))
        self._fault_pub = self.node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                                     reliable(10))

    def _on_clock(self, msg: Clock) -> None:
        self.sim_time = max(self.sim_time, from_time(msg.clock))

    def report_fault(self, message: str, values: dict[str, str]) -> None:
        """A process fault the runner injected, on /diagnostics (so the bag shows it)."""
        self._fault_pub.publish(status_array(self.node.get_clock().now().to_msg(),
                                             topics.RUNNER_FAULTS, topics.RUNNER, WARN, message,
                                             {k: str(v) for k, v in values.items()}))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if not status.name.endswith(topics.LOOP_SUFFIX):
                continue
            values = status_values(status)
            self.final_loop_seen |= values.get("final") == "true"
            t = max(float(values.get("sim_time_s", self.sim_time)), self.sim_time)
            if self.bar is not None:
                # set, not summed: a sum of rounded steps can pass the total by a hair
                self.bar.n = round(min(t, self.bar.total), 3)
                self.bar.refresh()
            self.sim_time = t

    def close_progress(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> "GraphWatch":
        return self

    def __exit__(self, *exc) -> None:
        self.close_progress()
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
