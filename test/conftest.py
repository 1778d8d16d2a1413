"""Test session set-up: every ROS process of this run is isolated on this machine.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` reserved for this run (lock
file per id) are set here, before any test imports rclpy; child processes inherit them.
"""
import os

from tactile_servo.graph import isolate_ros_environment

isolate_ros_environment()
assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
