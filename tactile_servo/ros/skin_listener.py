"""An in-process subscriber to the skin simulation's topics and the nodes' statuses (the demo,
the tests)."""
from __future__ import annotations

import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState, PointCloud2

from tactile_servo.ros import topics
from tactile_servo.ros.codecs import (LAYOUT_FIELDS, ImageError, from_time, image_to_array,
                                      read_layout_cloud, read_truth_message, status_values)
from tactile_servo.ros.qos import latched, reliable

__all__ = ["SkinListener"]


class SkinListener:
    """Collects frames, layout, ground truth, joint states and every node's latest status on
    /diagnostics (``statuses``: status name -> values); owns its rclpy context."""

    def __init__(self, node_name: str = "skin_listener", namespace: str = ""):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = Node(node_name, namespace=namespace, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.frames: list[tuple[float, np.ndarray]] = []
        self.malformed_frames = 0
        self.malformed_layouts = 0
        self.truth: list[tuple[float, float, float, float]] = []
        self.joints: list[tuple[float, list[float]]] = []
        self.layout: np.ndarray | None = None
        self.layout_msg: PointCloud2 | None = None
        self.node.create_subscription(Image, topics.SKIN_FRAME, self._on_frame, reliable(1000))
        self.node.create_subscription(Odometry, topics.CONTACT_TRUTH, self._on_truth,
                                      reliable(1000))
        self.node.create_subscription(JointState, topics.JOINT_STATES, self._on_joints,
                                      reliable(1000))
        self.node.create_subscription(PointCloud2, topics.SKIN_LAYOUT, self._on_layout, latched())
        self.clock: list[float] = []
        self.node.create_subscription(Clock, topics.CLOCK, lambda m: self.clock.append(
            from_time(m.clock)), reliable(1000))
        self.statuses: dict[str, dict[str, str]] = {}
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_status,
                                      reliable(1000))

    def _on_status(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            self.statuses[status.name] = status_values(status)

    def _on_frame(self, msg: Image) -> None:
        try:
            self.frames.append((from_time(msg.header.stamp), image_to_array(msg).copy()))
        except ImageError:
            self.malformed_frames += 1

    def _on_truth(self, msg: Odometry) -> None:
        t = read_truth_message(msg)
        self.truth.append((t.stamp_s, t.position_m, t.velocity_m_s, t.gap_m))

    def _on_joints(self, msg: JointState) -> None:
        self.joints.append((from_time(msg.header.stamp), list(msg.position)))

    def _on_layout(self, msg: PointCloud2) -> None:
        try:
            read_layout_cloud(msg)
        except ImageError:
            self.malformed_layouts += 1
            return
        self.layout_msg = msg
        self.layout = np.frombuffer(bytes(msg.data), dtype=np.float32).reshape(
            msg.width, len(LAYOUT_FIELDS))

    def spin_once(self, timeout_s: float = 0.01) -> bool:
        """Serve pending callbacks; returns False so it can sit in a polling predicate."""
        self.executor.spin_once(timeout_sec=timeout_s)
        return False

    def wait_subscribed(self, status_name: str, publisher, timeout_s: float = 60.0) -> None:
        """Until ``publisher`` (this listener's) and the subscriber it feeds have matched each
        other both ways: the publisher sees a subscriber, and the node whose /diagnostics status
        is ``status_name`` reports a publisher on that topic (``publishers.<topic>``). Only then
        does a message sent reach it (the reader may match the writer later than the writer
        matches the reader). TimeoutError after ``timeout_s``."""
        key = f"publishers.{publisher.topic_name}"
        deadline = time.monotonic() + timeout_s
        while not (publisher.get_subscription_count() > 0
                   and int(self.statuses.get(status_name, {}).get(key, 0)) > 0):
            if time.monotonic() > deadline:
                raise TimeoutError(f"{status_name} did not report {key} within {timeout_s:g} s "
                                   f"(last: {self.statuses.get(status_name)})")
            self.spin_once(0.01)

    def arrays(self) -> dict:
        """Everything received, as arrays (frames sorted by stamp)."""
        frames = sorted(self.frames, key=lambda f: f[0])
        truth = np.array(self.truth) if self.truth else np.zeros((0, 4))
        out = {"frame_t": np.array([f[0] for f in frames]),
               "frames": np.array([f[1] for f in frames]),
               "truth_t": truth[:, 0], "truth_c": truth[:, 1], "truth_v": truth[:, 2],
               "truth_gap": truth[:, 3]}
        if self.layout is not None:
            rows = self.layout[:, 3].astype(int)
            cols = self.layout[:, 4].astype(int)
            shape = frames[0][1].shape if frames else (rows.max() + 1, cols.max() + 1)
            mask = np.zeros(shape, dtype=bool)
            mask[rows, cols] = True
            out["layout_xy"] = self.layout[:, :2].astype(float)
            out["layout_mask"] = mask
            out["layout_offsets"] = self.layout[:, 5].astype(float)
        return out

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> "SkinListener":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
