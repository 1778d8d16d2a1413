"""A run's bag read back, message by message, with the project's codecs (no ROS at import).

:func:`decoded_messages` is the one pass every analysis reads a bag with; on the way it fills a
:class:`BagInfo` with what every bag says besides its paper's series. :func:`read_description`
finds the run's description among the bag's first messages.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from tactile_servo.ros import topics
from tactile_servo.ros.bag import (BagDamage, BagMessage, leading_stamp, message_class,
                                   read_messages, stamp_ns)
from tactile_servo.spec.run_description import DescriptionError, RunDescription

__all__ = ["BagInfo", "decoded_messages", "read_description"]


@dataclass
class BagInfo:
    """What every bag says besides its paper's series, collected while that is read: message
    counts, the simulator's last loop status (cumulative; ``final`` once its loop ended), every
    other node's last state (its counters and compute times) and
    the runner's process faults. (The run's description is read first, by
    :func:`read_description`: it says which analysis reads the series.)"""

    counts: dict[str, int] = field(default_factory=dict)
    loop: dict[str, str] = field(default_factory=dict)
    node_states: dict[str, dict[str, str]] = field(default_factory=dict)  # node -> last values
    process_faults: list[dict] = field(default_factory=list)
    damage: list[BagDamage] = field(default_factory=list)  # where the bag stops being readable
    # per series topic (one publisher each): messages whose header stamp is not later than an
    # earlier one's (a publisher stamps in order: out of order or duplicated is damage)
    stamps_out_of_order: dict[str, int] = field(default_factory=dict)

    def take(self, topic: str, msg) -> None:
        if topic != topics.DIAGNOSTICS:
            return
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name.endswith(topics.LOOP_SUFFIX):
                self.loop = values
            elif status.name.endswith(topics.STATE_SUFFIX):
                self.node_states[status.hardware_id] = values
            elif status.name == topics.RUNNER_FAULTS:
                self.process_faults.append({"event": values["event"], "node": values["node"],
                                            "sim_time_s": float(values["sim_time_s"])})


def decoded_messages(bag: str | Path, wanted: set[str], info: BagInfo,
                     raw: Callable[[BagMessage], None] | None = None):
    """``(topic, message)`` of every message on a ``wanted`` topic (absolute names) of a bag,
    deserialised with the installed message classes, in bag order; ``info`` gets every topic's
    message count and what :class:`BagInfo` collects; ``raw(message)``, if given, sees every
    message as stored (bytes, log and publish times). One pass."""
    from rclpy.serialization import deserialize_message  # the ros extra: only to read bags

    classes: dict[str, type] = {}
    stamped: dict[str, bool] = {}
    latest: dict[str, int] = {}
    for m in read_messages(bag, damage=info.damage):
        if m.topic not in wanted and m.topic != topics.DIAGNOSTICS:
            info.counts[m.topic] = info.counts.get(m.topic, 0) + 1
            if raw is not None:
                raw(m)
            continue
        try:
            if m.type not in classes:
                classes[m.type] = message_class(m.type)
            msg = deserialize_message(m.data, classes[m.type])
            info.take(m.topic, msg)
        # a record that passed the file's checks but is no message of its type (or of no type
        # installed here): the bag is unsound from here on
        except Exception as exc:  # noqa: BLE001
            info.damage.append(BagDamage(str(bag), -1, f"a message on {m.topic} at log time "
                                         f"{m.log_time_ns} ns does not decode as {m.type}: "
                                         f"{type(exc).__name__}", sum(info.counts.values())))
            return
        info.counts[m.topic] = info.counts.get(m.topic, 0) + 1
        if raw is not None:
            raw(m)
        # (/diagnostics has a publisher per node, each stamping on its own clock: no order)
        if m.topic in wanted and m.topic != topics.DIAGNOSTICS and \
                stamped.setdefault(m.type, leading_stamp(m.type)):
            stamp = stamp_ns(m.data)
            if stamp <= latest.get(m.topic, -1):
                info.stamps_out_of_order[m.topic] = info.stamps_out_of_order.get(m.topic, 0) + 1
            latest[m.topic] = max(stamp, latest.get(m.topic, -1))
        if m.topic in wanted:
            yield m.topic, msg


def read_description(bag: str | Path) -> RunDescription:
    """The run description among a bag's first messages (DescriptionError if it has none)."""
    from rclpy.serialization import deserialize_message  # the ros extra: only to read bags

    damage: list[BagDamage] = []
    for m in read_messages(bag, damage=damage):
        if m.topic == topics.DESCRIPTION:
            try:
                text = deserialize_message(m.data, message_class(m.type)).data
            except Exception as exc:  # noqa: BLE001 - damaged bytes: no description to read
                raise DescriptionError(f"{bag}: its run description does not decode "
                                       f"({type(exc).__name__}): give the experiment with "
                                       f"--experiment") from None
            return RunDescription.from_yaml(text, bag)
    if damage:
        raise DescriptionError(f"{bag}: no {topics.DESCRIPTION} before the damage: "
                               f"{damage[0].text()}")
    raise DescriptionError(f"{bag}: no {topics.DESCRIPTION} (recorded before the runner "
                           f"published one?): give the experiment with --experiment")
