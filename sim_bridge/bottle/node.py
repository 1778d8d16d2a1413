"""ROS 2 node ``bottle_sim``: the bottle-on-forearm world read out by the emulated skin.

Publishes (relative names; remap as usual):

* ``skin/frame`` (sensor_msgs/Image, 32FC1, rows x cols of the layout): force per tactel [N]
  (cell area pitch^2), 0 in cut-outs. ``header.stamp`` is the scan start; tactel ``i``'s row was
  sampled ``sample_offset_s`` later (see ``skin/layout``). Published when the scan completes.
* ``skin/layout`` (sensor_msgs/PointCloud2, latched / transient local): one point per tactel with
  calibrated position, row, col, sample_offset_s, dead (see tactile_servo.ros.codecs).
* ``joint_states`` (sensor_msgs/JointState): measured positions [rad], velocities [rad/s].
* ``sim/contact_truth`` (nav_msgs/Odometry, frame ``forearm_skin``): ground truth for evaluation
  only: ``pose.position.x`` = contact position c [m], ``.y`` = lateral position [m], ``.z`` = gap
  between bottle and skin [m] (0 in contact); ``twist.linear.x`` = dc/dt [m/s], ``.y`` = the
  lateral rate [m/s].
* ``/clock`` (rosgraph_msgs/Clock): the simulation time, in both clock modes.

Subscribes: ``joint_commands`` (sensor_msgs/JointState, names + positions, partial allowed) and
``sim/bottle_impulse`` (geometry_msgs/Vector3Stamped, N s, frame ``forearm_skin`` or ``world``).
Bad messages are rejected with a throttled error naming the field; the last valid command holds.
Clock, start-up gate, lockstep handshake and joint commands: :mod:`sim_bridge.sim_node`.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image, JointState, PointCloud2

from sim_bridge.bottle.simulation import BottleFrame, BottleSimulation, BottleSimulationConfig
from sim_bridge.sim_node import ClockConfig, SimNode, run_sim_node
from tactile_servo.core.config import ConfigError
from tactile_servo.core.errors import InputError, Rejection
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import (SKIN_FRAME_ID, image_32fc1, joint_state_message,
                                      layout_cloud, read_impulse_message, to_time, truth_message)
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.qos import latched, reliable

__all__ = ["BottleSimParams", "BottleSimNode", "main"]


@dataclass
class BottleSimParams:
    clock: ClockConfig = field(default_factory=ClockConfig)
    sim: BottleSimulationConfig = field(default_factory=BottleSimulationConfig)


class BottleSimNode(SimNode):
    """Thin node around :class:`sim_bridge.bottle.simulation.BottleSimulation` (another body on
    the same forearm: a subclass names its node, parameters and simulation, as
    :class:`sim_bridge.ball.node.BallSimNode`)."""

    node_name = "bottle_sim"
    params_type: type = BottleSimParams
    simulation_type: type = BottleSimulation

    def __init__(self, **kwargs):
        super().__init__(self.node_name, self.params_type, **kwargs)
        try:
            self.sim = self.simulation_type(self.params.sim)
        except ConfigError as exc:
            raise exc.with_prefix("sim.") from exc
        self.pub_frame = self.create_publisher(Image, topics.SKIN_FRAME, reliable())
        self.pub_layout = self.create_publisher(PointCloud2, topics.SKIN_LAYOUT, latched())
        self.pub_joints = self.create_publisher(JointState, topics.JOINT_STATES, reliable())
        self.pub_truth = self.create_publisher(Odometry, topics.CONTACT_TRUTH, reliable())
        self.attach_world(self.sim, self.params.sim.world.arm.initial_positions_rad)
        self.subscribe(Vector3Stamped, topics.BOTTLE_IMPULSE, self.on_impulse)

        cal = self.sim.calibration
        rows, cols = cal.layout.cell_index
        self.pub_layout.publish(layout_cloud(cal.positions_m, rows, cols,
                                             self.sim.skin.sample_offsets_s, cal.dead,
                                             SKIN_FRAME_ID, to_time(0.0)))
        self._frame_msg = Image()
        self._frame_msg.header.frame_id = SKIN_FRAME_ID
        self.get_logger().info(
            f"{self.node_name} world up: {cal.layout.count} tactels ({cal.layout.rows}x{cal.layout.cols}), "
            f"physics {self.params.sim.world.physics.rate_hz:g} Hz, scan "
            f"{self.params.sim.skin.scan.frame_rate_hz:g} Hz, clock {self.params.clock.mode}")

    def on_impulse(self, msg: Vector3Stamped) -> None:
        try:
            frame, v = read_impulse_message(msg)
        except InputError as exc:
            self.reject(topics.BOTTLE_IMPULSE, Rejection(exc, "push ignored"))
            return
        if frame == SKIN_FRAME_ID:
            world = self.sim.world
            v = sum(v[i] * world.skin_axis_world(i) for i in range(3))
        self.sim.world.apply_impulse(v)
        self.get_logger().info(f"push of {np.round(v, 6).tolist()} N s (world) received at sim "
                               f"time {self.sim.time_s:.4f} s: applied in the next step")

    def publish_frame(self, result: BottleFrame) -> float | None:
        now = to_time(self.sim.time_s)
        if result.delivered:
            msg = image_32fc1(self.sim.calibration.layout.to_image(result.frame.forces_n),
                              self._frame_msg)
            msg.header.stamp = to_time(result.frame.stamp_s)
            self.pub_frame.publish(msg)
        self.pub_joints.publish(joint_state_message(now, self.sim.joint_names,
                                                    result.joint_positions,
                                                    result.joint_velocities))
        t = result.truth
        self.pub_truth.publish(truth_message(now, t.position_m, t.lateral_m, t.gap_m,
                                             t.velocity_m_s, t.lateral_velocity_m_s))
        return result.frame.stamp_s if result.delivered else None


def main(args=None) -> int:
    return spin_node(BottleSimNode, "bottle_sim", args, loop=run_sim_node)


if __name__ == "__main__":
    sys.exit(main())
