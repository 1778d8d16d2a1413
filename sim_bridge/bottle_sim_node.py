"""ROS 2 node ``bottle_sim``: the bottle-on-forearm world read out by the emulated skin.

Publishes (relative names; remap as usual):

* ``skin/frame`` (sensor_msgs/Image, 32FC1, rows x cols of the layout): force per tactel [N]
  (cell area pitch^2), 0 in cut-outs. ``header.stamp`` is the scan start; tactel ``i``'s row was
  sampled ``sample_offset_s`` later (see ``skin/layout``). Published when the scan completes.
* ``skin/layout`` (sensor_msgs/PointCloud2, latched / transient local): one point per tactel with
  calibrated position, row, col, sample_offset_s, dead (see tactile_servo.ros.messages).
* ``joint_states`` (sensor_msgs/JointState): measured positions [rad], velocities [rad/s].
* ``sim/contact_truth`` (nav_msgs/Odometry, frame ``forearm_skin``): ground truth for evaluation
  only: ``pose.position.x`` = contact position c [m], ``.y`` = lateral position [m], ``.z`` = gap
  between bottle and skin [m] (0 in contact); ``twist.linear.x`` = dc/dt [m/s].
* ``/clock`` (rosgraph_msgs/Clock): the simulation time, in both clock modes.

Subscribes: ``joint_commands`` (sensor_msgs/JointState, names + positions, partial allowed) and
``sim/bottle_impulse`` (geometry_msgs/Vector3Stamped, N s, frame ``forearm_skin`` or ``world``).
Bad messages are rejected with a throttled error naming the field; the last valid command holds.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import rclpy
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState, PointCloud2

from sim_bridge.arm_world import JOINT_NAMES
from sim_bridge.skin_sim import SimulationConfig, SkinSimulation
from tactile_servo.core.commands import CommandError, JointLimits, merge_joint_command
from tactile_servo.core.config import ConfigError, param
from tactile_servo.ros.messages import from_time, image_32fc1, layout_cloud, to_time
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.throttle import RejectLog

SKIN_FRAME = "forearm_skin"
MAX_IMPULSE_N_S = 10.0


@dataclass
class ClockConfig:
    mode: str = param("lockstep", "lockstep: as fast as allowed, deterministic; realtime: paced "
                      "by the wall clock", choices=("lockstep", "realtime"))
    max_realtime_factor: float = param(
        0.0, "lockstep only: upper bound on sim time / wall time (0 = unbounded)", low=0.0,
        high=1000.0)
    duration_s: float = param(0.0, "stop after this much sim time (0 = run until shut down)",
                              unit="s", low=0.0)
    wait_for_command: bool = param(
        False, "lockstep only: after each frame, wait for a joint command stamped at or after "
        "it (the controller graph's answer), so the loop closes the same way at any speed")
    command_timeout_s: float = param(2.0, "wall time to wait for that command before going on "
                                     "(counted and logged)", unit="s", low=0.001, high=600.0)
    start_when_subscribed: list[str] = param(
        [], "hold sim time at 0 until each of these published topics has a subscriber, or "
        "'topic:N' N of them (a graph that records from the first frame)")
    start_timeout_s: float = param(30.0, "give up waiting for those subscribers after this long",
                                   unit="s", low=0.0)
    start_settle_s: float = param(
        0.5, "wall time to wait after they matched (the reader may match the writer later than "
        "the writer matches the reader)", unit="s", low=0.0, high=10.0)


@dataclass
class BottleSimParams:
    clock: ClockConfig = field(default_factory=ClockConfig)
    sim: SimulationConfig = field(default_factory=SimulationConfig)


class BottleSimNode(Node):
    """Thin node around :class:`sim_bridge.skin_sim.SkinSimulation`."""

    def __init__(self, **kwargs):
        super().__init__("bottle_sim", **kwargs)
        self.params: BottleSimParams = declare_config(self, BottleSimParams)
        reject_unknown_parameters(self)
        try:
            self.sim = SkinSimulation(self.params.sim)
        except ConfigError as exc:
            raise exc.with_prefix("sim.") from exc
        world = self.sim.world
        self.limits = JointLimits(JOINT_NAMES, world.lower, world.upper)
        self.command = np.array(self.params.sim.world.arm.initial_positions_rad, dtype=float)
        self.rejects = RejectLog(self.get_logger())
        self.last_command_stamp = -math.inf  # of any message on joint_commands, valid or not
        self.last_frame_stamp = -math.inf
        self.command_timeouts = 0

        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                              history=HistoryPolicy.KEEP_LAST)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub_frame = self.create_publisher(Image, "skin/frame", reliable)
        self.pub_layout = self.create_publisher(PointCloud2, "skin/layout", latched)
        self.pub_joints = self.create_publisher(JointState, "joint_states", reliable)
        self.pub_truth = self.create_publisher(Odometry, "sim/contact_truth", reliable)
        self.pub_clock = self.create_publisher(Clock, "/clock", reliable)
        sub = self.create_subscription(JointState, "joint_commands", self.on_joint_command,
                                       reliable)
        self.command_topic = sub.topic_name
        self.create_subscription(Vector3Stamped, "sim/bottle_impulse", self.on_impulse, reliable)

        cal = self.sim.calibration
        rows, cols = cal.layout.cell_index
        self.pub_layout.publish(layout_cloud(cal.positions_m, rows, cols,
                                             self.sim.skin.sample_offsets_s, cal.dead, SKIN_FRAME,
                                             to_time(0.0)))
        self._frame_msg = Image()
        self._frame_msg.header.frame_id = SKIN_FRAME
        self.get_logger().info(
            f"bottle world up: {cal.layout.count} tactels ({cal.layout.rows}x{cal.layout.cols}), "
            f"physics {self.params.sim.world.physics.rate_hz:g} Hz, scan "
            f"{self.params.sim.skin.scan.frame_rate_hz:g} Hz, clock {self.params.clock.mode}")

    # -- inputs -----------------------------------------------------------------------------------
    def _reject(self, topic: str, error: CommandError) -> None:
        self.rejects.reject(topic, error.field, str(error), "last valid command held")

    def on_joint_command(self, msg: JointState) -> None:
        self.last_command_stamp = max(self.last_command_stamp, from_time(msg.header.stamp))
        try:
            self.command = merge_joint_command(msg.name, msg.position, self.limits, self.command)
        except CommandError as exc:
            self._reject("joint_commands", exc)
            return
        self.sim.world.set_joint_command(self.command)

    def on_impulse(self, msg: Vector3Stamped) -> None:
        v = np.array([msg.vector.x, msg.vector.y, msg.vector.z])
        frame = msg.header.frame_id or SKIN_FRAME
        if frame not in (SKIN_FRAME, "world"):
            self._reject("sim/bottle_impulse",
                         CommandError("header.frame_id", f"'{frame}' is neither "
                                                         f"'{SKIN_FRAME}' nor 'world'"))
            return
        for axis, value in zip("xyz", v):
            if not math.isfinite(value) or abs(value) > MAX_IMPULSE_N_S:
                self._reject("sim/bottle_impulse",
                             CommandError(f"vector.{axis}", f"{value} N s is not finite or beyond "
                                                            f"+-{MAX_IMPULSE_N_S} N s"))
                return
        if frame == SKIN_FRAME:
            world = self.sim.world
            v = sum(v[i] * world.skin_axis_world(i) for i in range(3))
        self.sim.world.apply_impulse(v)

    # -- one frame --------------------------------------------------------------------------------
    def step_and_publish(self) -> None:
        result = self.sim.step_frame()
        now = to_time(self.sim.time_s)
        self.pub_clock.publish(Clock(clock=now))

        msg = image_32fc1(self.sim.calibration.layout.to_image(result.frame.forces_n),
                          self._frame_msg)
        msg.header.stamp = to_time(result.frame.stamp_s)
        self.last_frame_stamp = result.frame.stamp_s
        self.pub_frame.publish(msg)

        joints = JointState()
        joints.header.stamp = now
        joints.name = list(JOINT_NAMES)
        joints.position = result.joint_positions.tolist()
        joints.velocity = result.joint_velocities.tolist()
        self.pub_joints.publish(joints)

        truth = Odometry()
        truth.header.stamp = now
        truth.header.frame_id = SKIN_FRAME
        truth.child_frame_id = "bottle_contact"
        truth.pose.pose.position.x = result.truth.position_m
        truth.pose.pose.position.y = result.truth.lateral_m
        truth.pose.pose.position.z = result.truth.gap_m
        truth.pose.pose.orientation.w = 1.0
        truth.twist.twist.linear.x = result.truth.velocity_m_s
        self.pub_truth.publish(truth)

    def finished(self) -> bool:
        duration = self.params.clock.duration_s
        return duration > 0.0 and self.sim.time_s >= duration - 1e-9

    def close(self) -> None:
        self.sim.close()


def wait_for_command(node: BottleSimNode, executor) -> None:
    """Lockstep handshake: serve callbacks until a command answers the last frame."""
    timeout = node.params.clock.command_timeout_s
    deadline = time.monotonic() + timeout
    # a command stamped within the frame (features carry the rows' sample time) answers it
    while rclpy.ok() and node.last_command_stamp < node.last_frame_stamp - 1e-9:
        if time.monotonic() > deadline:
            node.command_timeouts += 1
            node.get_logger().warning(
                f"no joint command for the frame at {node.last_frame_stamp:.4f} s within "
                f"{timeout:g} s ({node.command_timeouts} timeouts): going on",
                throttle_duration_sec=1.0)
            return
        executor.spin_once(timeout_sec=0.01)


def wait_for_subscribers(node: BottleSimNode, executor) -> None:
    """Hold the simulation until the topics in ``clock.start_when_subscribed`` have readers
    (and, with ``clock.wait_for_command``, ``joint_commands`` has a writer)."""
    cfg = node.params.clock
    lockstep_ack = cfg.wait_for_command and cfg.mode == "lockstep"
    if not cfg.start_when_subscribed and not lockstep_ack:
        return
    publishers = {p.topic_name.lstrip("/"): p for p in
                  (node.pub_frame, node.pub_layout, node.pub_joints, node.pub_truth,
                   node.pub_clock)}
    wanted = []  # (publisher, fewest subscribers); an entry is "topic" or "topic:count"
    for entry in cfg.start_when_subscribed:
        topic, _, count = entry.partition(":")
        if topic.lstrip("/") not in publishers or (count and not count.isdigit()):
            raise ConfigError("clock.start_when_subscribed", cfg.start_when_subscribed,
                              f"entries 'topic' or 'topic:count' for topics this node "
                              f"publishes ({', '.join(sorted(publishers))})")
        wanted.append((publishers[topic.lstrip("/")], int(count or 1)))
    deadline = time.monotonic() + cfg.start_timeout_s
    while rclpy.ok():
        unmatched = [f"{p.topic_name} ({p.get_subscription_count()}/{n} subscribers)"
                     for p, n in wanted if p.get_subscription_count() < n]
        if lockstep_ack and node.count_publishers(node.command_topic) == 0:
            unmatched.append(node.command_topic + " (no publisher)")
        if not unmatched:
            break
        if time.monotonic() > deadline:
            raise TimeoutError(f"still waiting for {unmatched} after {cfg.start_timeout_s:g} s "
                               f"(clock.start_when_subscribed)")
        executor.spin_once(timeout_sec=0.01)
    settle_until = time.monotonic() + cfg.start_settle_s
    while rclpy.ok() and time.monotonic() < settle_until:
        executor.spin_once(timeout_sec=0.01)


def run(node: BottleSimNode, executor) -> None:
    """The node's own loop: serve callbacks, step one frame, pace by the clock mode."""
    wait_for_subscribers(node, executor)
    period = node.sim.frame_period_s
    cfg = node.params.clock
    pace = 1.0 if cfg.mode == "realtime" else cfg.max_realtime_factor
    handshake = cfg.mode == "lockstep" and cfg.wait_for_command
    start_wall = time.perf_counter()
    overruns = 0
    try:
        while rclpy.ok() and not node.finished():
            executor.spin_once(timeout_sec=0.0)
            node.step_and_publish()
            if handshake:
                wait_for_command(node, executor)
            if pace > 0.0:
                due = start_wall + node.sim.time_s / pace
                lag = time.perf_counter() - due
                if lag < 0.0:
                    time.sleep(-lag)
                elif lag > period and cfg.mode == "realtime":
                    overruns += 1
                    start_wall += lag  # do not burst to catch up; count it instead
    finally:  # also on Ctrl-C / SIGINT
        wall = time.perf_counter() - start_wall
        node.get_logger().info(
            f"stopped at sim time {node.sim.time_s:.3f} s after {wall:.2f} s wall "
            f"({node.sim.time_s / max(wall, 1e-9):.1f}x real time), {overruns} real-time "
            f"overruns, {node.rejects.count} rejected messages, "
            f"{node.command_timeouts} command timeouts")


def main(args=None) -> int:
    return spin_node(BottleSimNode, "bottle_sim", args, loop=run)


if __name__ == "__main__":
    sys.exit(main())
