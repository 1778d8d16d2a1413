"""``tactile-servo add-tf BAG --out NEW``: a copy of a bag with ``/tf`` from its joint states.

Foxglove's 3-D panel places links by ``/tf``. On a ROS install the scene publisher publishes it
and the recorder records it; with the PyPI wheels there is no tf2_msgs, so bags recorded here
have none. This writes every message of BAG to NEW and, for every ``--every``-th joint state,
a ``tf2_msgs/msg/TFMessage`` (forward kinematics of the URDF with pinocchio, the bytes written
by :func:`tactile_servo.ros.scene_messages.tf_message_cdr`) at the same log time.
"""
from __future__ import annotations

from pathlib import Path

from tactile_servo.bag import BagWriter, bag_topics, qos_profile, read_messages

__all__ = ["add_tf", "main"]

JOINT_STATES = "/joint_states"


def add_tf(bag: str | Path, target: str | Path, urdf: str | Path, every: int = 1) -> int:
    """Copy ``bag`` to ``target`` with /tf added; returns the number of TF messages."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from tactile_servo.core.robot_frames import RobotFrames
    from tactile_servo.ros.messages import from_time
    from tactile_servo.ros.scene_messages import TF_TOPIC, TF_TYPE, tf_definition, tf_message_cdr

    topics = bag_topics(bag)
    if JOINT_STATES not in topics:
        raise ValueError(f"{bag}: no {JOINT_STATES} to compute /tf from")
    if TF_TOPIC in topics:
        raise ValueError(f"{bag} has {TF_TOPIC} already")
    frames = RobotFrames(urdf)
    writer = BagWriter(Path(target))
    for topic, info in sorted(topics.items()):
        writer.add_topic(topic, info.type, info.qos)
    writer.add_topic(TF_TOPIC, TF_TYPE, [qos_profile()], definition=tf_definition())
    count = seen = 0
    try:
        for m in read_messages(bag):
            writer.write(m.topic, m.data, m.log_time_ns)
            if m.topic != JOINT_STATES:
                continue
            seen += 1
            if (seen - 1) % every:
                continue
            msg = deserialize_message(m.data, JointState)
            writer.write(TF_TOPIC, tf_message_cdr(from_time(msg.header.stamp), frames.transforms(
                list(msg.name), list(msg.position))), m.log_time_ns)
            count += 1
    finally:
        writer.close()
    return count


def main(args) -> int:
    from tactile_servo.core.robot import urdf_path

    urdf = urdf_path(args.urdf)
    n = add_tf(args.bag, args.out, urdf, args.every)
    print(f"wrote {args.out}: the bag with {n} /tf messages from {JOINT_STATES} ({urdf.name})")
    return 0
