"""The project's ROS 2 nodes: thin wrappers around tactile_servo.core (one class and main each)."""
