"""``tactile-servo add-tf BAG --out NEW``: a copy of a bag with ``/tf`` from its joint states.

Foxglove's 3-D panel places links by ``/tf``. On a ROS install the scene publisher publishes it
and the recorder records it; with the PyPI wheels there is no tf2_msgs, so bags recorded here
have none. This writes every message of BAG to NEW and, for every ``--every``-th joint state,
a ``tf2_msgs/msg/TFMessage`` (forward kinematics of the URDF with pinocchio, the bytes written
by :func:`tactile_servo.ros.codecs.tf_message_cdr`) at the same log time.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tactile_servo.core.robot import urdf_path
from tactile_servo.core.robot_frames import RobotFrames
from tactile_servo.ros import topics
from tactile_servo.ros.bag import BagDamage, BagWriter, bag_topics, qos_profile, read_messages
from tactile_servo.spec.arguments import COUNT

__all__ = ["add_tf", "add_arguments", "main"]

JOINT_STATES = topics.absolute(topics.JOINT_STATES)


def add_tf(bag: str | Path, target: str | Path, urdf: str | Path, every: int = 1,
           damage: list[BagDamage] | None = None) -> int:
    """Copy ``bag`` to ``target`` with /tf added; returns the number of TF messages. A bag
    damaged part-way is copied as far as it is sound (``damage`` gets where it stops)."""
    damage = [] if damage is None else damage
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    # the ROS message packages (the ros extra) only where they are used: the command line
    # works without ROS
    from tactile_servo.ros.codecs import TF_TYPE, from_time, tf_definition, tf_message_cdr

    recorded = bag_topics(bag)
    if JOINT_STATES not in recorded:
        raise ValueError(f"{bag}: no {JOINT_STATES} to compute /tf from")
    if topics.TF in recorded:
        raise ValueError(f"{bag} has {topics.TF} already")
    frames = RobotFrames(urdf)
    writer = BagWriter(Path(target))
    for topic, info in sorted(recorded.items()):
        writer.add_topic(topic, info.type, info.qos)
    writer.add_topic(topics.TF, TF_TYPE, [qos_profile()], definition=tf_definition())
    writer.add_topic(topics.TF_STATIC, TF_TYPE,
                     [qos_profile(durability="transient_local", depth=1)],
                     definition=tf_definition())
    count = seen = 0
    static_written = False
    try:
        for m in read_messages(bag, damage=damage):
            if not static_written:  # the fixed joints, once, at the bag's start
                writer.write(topics.TF_STATIC, tf_message_cdr(m.log_time_ns * 1e-9,
                                                              frames.static_transforms()),
                             m.log_time_ns)
                static_written = True
            writer.write(m.topic, m.data, m.log_time_ns)
            if m.topic != JOINT_STATES:
                continue
            seen += 1
            if (seen - 1) % every:
                continue
            try:
                msg = deserialize_message(m.data, JointState)
            except Exception as exc:  # noqa: BLE001 - damaged bytes: the copy stops here
                damage.append(BagDamage(str(bag), -1, f"a joint state at log time "
                                        f"{m.log_time_ns} ns does not decode "
                                        f"({type(exc).__name__})", seen - 1))
                break
            writer.write(topics.TF, tf_message_cdr(from_time(msg.header.stamp),
                                                   frames.moving_transforms(
                list(msg.name), list(msg.position))), m.log_time_ns)
            count += 1
    finally:
        writer.close()
    return count


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="a rosbag2 MCAP folder")
    parser.add_argument("--out", required=True, help="the new bag folder")
    parser.add_argument("--urdf", default="trx_arm.urdf",
                        help="the robot's URDF (package urdf folder or a path; pad_robot.urdf "
                             "for paper 001), default trx_arm.urdf")
    parser.add_argument("--every", type=COUNT, default=1,
                        help="a /tf for every k-th joint state")


def main(args: argparse.Namespace) -> int:
    urdf = urdf_path(args.urdf)
    damage: list[BagDamage] = []
    n = add_tf(args.bag, args.out, urdf, args.every, damage)
    for d in damage:
        print(f"the bag is damaged: {d.text()}; copied up to there", file=sys.stderr)
    print(f"wrote {args.out}: the bag with {n} /tf messages from {JOINT_STATES} ({urdf.name})")
    return 0
