"""ROS 2 node ``tactile_features``: pressure frames -> contact features y = [c, c_dot] (eq. 1-3).

Subscribes ``skin/frame`` (sensor_msgs/Image 32FC1, force per tactel [N]). Loads the skin layout
and calibration files (the same the skin uses: calibrated positions, dead tactels, scan timing).

Publishes, once per valid frame:

* ``tactile/features`` (nav_msgs/Odometry, frame ``forearm_skin``): ``pose.pose.position.x`` = c [m]
  (centre of pressure of the contact region along the forearm), ``.y`` = across [m];
  ``twist.twist.linear.x`` = c_dot [m/s] (the configured velocity filter). ``child_frame_id`` is
  ``contact`` or ``no_contact``; without contact, c holds its last value and c_dot is 0.
  ``header.stamp`` is the effective sample time of the region (scan start + force-weighted row
  offset), ``>=`` the frame's stamp.
* ``tactile/contact_info`` (sensor_msgs/JointState used as a stamped named vector): names
  ``normal_force_n``, ``contact_area_m2``, ``region_tactels``, ``in_contact`` (1/0) in ``position``.

Frames of the wrong encoding or size, or with NaN/inf tactels, are rejected with an error naming
the field; nothing is published for them.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, JointState

from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.errors import InputError
from tactile_servo.core.features import (ContactExtractor, FeatureConfig, VelocityEstimator,
                                         VelocityFilterConfig)
from tactile_servo.core.skin_layout import LayoutError, SkinCalibration, SkinLayout
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.messages import from_time, image_to_array, to_time
from tactile_servo.ros.node_main import spin_node
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.throttle import RejectLog

SKIN_FRAME = "forearm_skin"
CONTACT_INFO_NAMES = ["normal_force_n", "contact_area_m2", "region_tactels", "in_contact"]


@dataclass
class SkinFiles:
    layout_file: str = param("skin/forearm_layout.yaml", "tactel layout (relative: config/)")
    calibration_file: str = param("skin/forearm_calibration.csv",
                                  "per-tactel calibration (positions, dead tactels)")
    frame_rate_hz: float = param(300.0, "scan rate, for the rows' sample times", unit="Hz",
                                 low=1.0, high=5000.0)


@dataclass
class TactileFeaturesParams:
    skin_files: SkinFiles = field(default_factory=SkinFiles)
    features: FeatureConfig = field(default_factory=FeatureConfig)
    velocity: VelocityFilterConfig = field(default_factory=VelocityFilterConfig)


class TactileFeaturesNode(Node):
    def __init__(self, **kwargs):
        super().__init__("tactile_features", **kwargs)
        self.params: TactileFeaturesParams = declare_config(self, TactileFeaturesParams)
        reject_unknown_parameters(self)
        files = self.params.skin_files
        try:
            layout = SkinLayout.load(resolve_config_path(files.layout_file))
            calibration = SkinCalibration.load(resolve_config_path(files.calibration_file), layout)
        except LayoutError as exc:
            raise ConfigError("skin_files", files.layout_file, f"readable files ({exc})") from exc
        rows, _ = layout.cell_index
        offsets = layout.row_sample_offsets(1.0 / files.frame_rate_hz)[rows]
        self.extractor = ContactExtractor(calibration, self.params.features, offsets)
        self.velocity = VelocityEstimator(self.params.velocity)
        self.last_position = math.nan
        self.rejects = RejectLog(self.get_logger())
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_features = self.create_publisher(Odometry, "tactile/features", qos)
        self.pub_info = self.create_publisher(JointState, "tactile/contact_info", qos)
        self.create_subscription(Image, "skin/frame", self.on_frame, qos)
        self.get_logger().info(f"features of {layout.count} tactels, velocity filter "
                               f"'{self.params.velocity.kind}'")

    def on_frame(self, msg: Image) -> None:
        try:
            image = image_to_array(msg, self.extractor.shape)
            f = self.extractor.extract(from_time(msg.header.stamp), image)
            if f.in_contact:
                c_dot = self.velocity.update(f.stamp_s, f.position_m)
                self.last_position = f.position_m
            else:
                self.velocity.reset()
                c_dot = 0.0
        except InputError as exc:  # ImageError, FrameError
            self.rejects.reject("skin/frame", exc.field, str(exc), "frame skipped")
            return
        stamp = to_time(f.stamp_s)
        out = Odometry()
        out.header.stamp = stamp
        out.header.frame_id = SKIN_FRAME
        out.child_frame_id = "contact" if f.in_contact else "no_contact"
        out.pose.pose.position.x = f.position_m if f.in_contact else (
            self.last_position if math.isfinite(self.last_position) else 0.0)
        out.pose.pose.position.y = f.lateral_m if f.in_contact else 0.0
        out.pose.pose.orientation.w = 1.0
        out.twist.twist.linear.x = c_dot
        self.pub_features.publish(out)
        info = JointState()
        info.header = out.header
        info.name = CONTACT_INFO_NAMES
        info.position = [f.force_n, f.area_m2, float(f.region_tactels), float(f.in_contact)]
        self.pub_info.publish(info)


def main(args=None) -> int:
    return spin_node(TactileFeaturesNode, "tactile_features", args)


if __name__ == "__main__":
    sys.exit(main())
