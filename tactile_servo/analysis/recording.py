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
from tactile_servo.ros.bag import BagMessage, message_class, read_messages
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
    for m in read_messages(bag):
        info.counts[m.topic] = info.counts.get(m.topic, 0) + 1
        if raw is not None:
            raw(m)
        if m.topic not in wanted and m.topic != topics.DIAGNOSTICS:
            continue
        if m.type not in classes:
            classes[m.type] = message_class(m.type)
        msg = deserialize_message(m.data, classes[m.type])
        info.take(m.topic, msg)
        if m.topic in wanted:
            yield m.topic, msg


def read_description(bag: str | Path) -> RunDescription:
    """The run description among a bag's first messages (DescriptionError if it has none)."""
    from rclpy.serialization import deserialize_message  # the ros extra: only to read bags

    for m in read_messages(bag):
        if m.topic == topics.DESCRIPTION:
            return RunDescription.from_yaml(deserialize_message(m.data, message_class(m.type))
                                            .data, bag)
    raise DescriptionError(f"{bag}: no {topics.DESCRIPTION} (recorded before the runner "
                           f"published one?): give the experiment with --experiment")
