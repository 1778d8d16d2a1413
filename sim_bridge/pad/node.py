"""ROS 2 node ``pad_sim``: paper 001's pad robot over an abacus-like object, read by the pad.

Publishes (relative names; remap as usual):

* ``pad/image`` (sensor_msgs/Image, 32FC1, rows x cols of the pad): pressure per barometer
  [kPa], ``header.stamp`` the read-out time (the end of the pad period), ``frame_id``
  ``pad_face``;
* ``pad/layout`` (sensor_msgs/PointCloud2, latched / transient local): one point per barometer
  with its position on the face (x across, y along the object, z = 0), row, col,
  sample_offset_s (0: all read at once), dead (0) (tactile_servo.ros.codecs.layout_cloud);
* ``joint_states`` (sensor_msgs/JointState): measured stage positions (pad_y, pad_z [m], pad_roll
  [rad]) and velocities;
* ``sim/pad_contact`` (geometry_msgs/WrenchStamped, frame ``pad_face``): ground truth for
  evaluation only: ``wrench.force.z`` = the total contact force between pad and object [N];
* ``/clock`` (rosgraph_msgs/Clock).

Subscribes ``joint_commands`` (sensor_msgs/JointState by name, partial allowed); bad commands are
rejected naming the field and the last valid one holds. Clock, start-up gate and lockstep
handshake: :mod:`sim_bridge.sim_node`.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import Image, JointState, PointCloud2

from sim_bridge.pad.simulation import PadFrame, PadSimulation, PadSimulationConfig
from sim_bridge.sim_node import ClockConfig, SimNode, run_sim_node
from tactile_servo.core.config import ConfigError
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import (PAD_FRAME_ID, image_32fc1, joint_state_message, layout_cloud,
                                      pad_contact_message, to_time)
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.qos import latched, reliable

__all__ = ["PadSimParams", "PadSimNode", "main"]


@dataclass
class PadSimParams:
    clock: ClockConfig = field(default_factory=ClockConfig)
    sim: PadSimulationConfig = field(default_factory=PadSimulationConfig)


class PadSimNode(SimNode):
    """Thin node around :class:`sim_bridge.pad.simulation.PadSimulation`."""

    def __init__(self, **kwargs):
        super().__init__("pad_sim", PadSimParams, **kwargs)
        try:
            self.sim = PadSimulation(self.params.sim)
        except ConfigError as exc:
            raise exc.with_prefix("sim.") from exc
        self.pub_image = self.create_publisher(Image, topics.PAD_IMAGE, reliable())
        self.pub_layout = self.create_publisher(PointCloud2, topics.PAD_LAYOUT, latched())
        self.pub_joints = self.create_publisher(JointState, topics.JOINT_STATES, reliable())
        self.pub_contact = self.create_publisher(WrenchStamped, topics.PAD_CONTACT, reliable())
        self.attach_world(self.sim, self.params.sim.world.initial_pose)
        pad = self.sim.pad
        rows, cols = np.indices(pad.shape)
        xy = pad.positions_m
        n = len(xy)
        self.pub_layout.publish(layout_cloud(np.column_stack([xy, np.zeros(n)]), rows.ravel(),
                                             cols.ravel(), np.zeros(n), np.zeros(n), PAD_FRAME_ID,
                                             to_time(0.0)))
        self._image = Image()
        self._image.header.frame_id = PAD_FRAME_ID
        lay = self.params.sim.pad.layout
        self.get_logger().info(
            f"pad world up: object {self.sim.world.object.name}, {lay.rows}x{lay.cols} "
            f"barometers at {lay.pitch_m * 1e3:g} mm, {lay.frame_rate_hz:g} Hz, clock "
            f"{self.params.clock.mode}")

    def publish_frame(self, frame: PadFrame) -> float | None:
        stamp = to_time(frame.stamp_s)
        # joint states before the image: the IK anchors on the first before the servo answers
        self.pub_joints.publish(joint_state_message(stamp, self.sim.joint_names,
                                                    frame.joint_positions,
                                                    frame.joint_velocities))
        self.pub_contact.publish(pad_contact_message(stamp, frame.contact_force_n))
        msg = image_32fc1(frame.image_kpa, self._image)
        msg.header.stamp = stamp
        self.pub_image.publish(msg)
        return frame.stamp_s


def main(args=None) -> int:
    return spin_node(PadSimNode, "pad_sim", args, loop=run_sim_node)


if __name__ == "__main__":
    sys.exit(main())
