"""The ROS 2 layer: parameter declaration, message conversion, process bringup helpers.

Everything under ``tactile_servo.ros`` may import rclpy; nothing in ``tactile_servo.core`` does.
"""
