"""An in-process subscriber to the skin simulation's topics (demo, tests, analysis)."""
from __future__ import annotations

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState, PointCloud2

from tactile_servo.ros.messages import (LAYOUT_FIELDS, ImageError, from_time, image_to_array,
                                        read_layout_cloud)

__all__ = ["SkinListener"]


class SkinListener:
    """Collects frames, layout, ground truth and joint states; owns its rclpy context."""

    def __init__(self, node_name: str = "skin_listener", namespace: str = ""):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = Node(node_name, namespace=namespace, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.frames: list[tuple[float, np.ndarray]] = []
        self.malformed_frames = 0
        self.malformed_layouts = 0
        self.truth: list[tuple[float, float, float, float]] = []
        self.joints: list[tuple[float, list[float]]] = []
        self.layout: np.ndarray | None = None
        self.layout_msg: PointCloud2 | None = None
        self.node.create_subscription(Image, "skin/frame", self._on_frame, reliable)
        self.node.create_subscription(Odometry, "sim/contact_truth", self._on_truth, reliable)
        self.node.create_subscription(JointState, "joint_states", self._on_joints, reliable)
        self.node.create_subscription(PointCloud2, "skin/layout", self._on_layout, latched)
        self.clock: list[float] = []
        self.node.create_subscription(Clock, "/clock", lambda m: self.clock.append(
            from_time(m.clock)), reliable)

    def _on_frame(self, msg: Image) -> None:
        try:
            self.frames.append((from_time(msg.header.stamp), image_to_array(msg).copy()))
        except ImageError:
            self.malformed_frames += 1

    def _on_truth(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        self.truth.append((from_time(msg.header.stamp), p.x, msg.twist.twist.linear.x, p.z))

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
