"""The named nodes in this process, fed a bag's inputs in lockstep (``tactile-servo replay``).

One rclpy context (the parameter file as its ``--params-file``), the nodes created from their
classes as their executables create them, and a feeder node: a publisher per input topic (the
recorded QoS) and a raw subscription per output topic, all on one executor. Lockstep rule: an
input is published once every output topic has the messages the recording has stamped before
that input's stamp (:class:`_Answers`; see :mod:`tactile_servo.tools.replay`).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import String
from tqdm import tqdm

from tactile_servo.nodes.registry import node_class
from tactile_servo.ros import topics
from tactile_servo.ros.bag import (BagDamage, BagError, BagWriter, bag_topics, leading_stamp,
                                   message_class, qos_profile, read_messages, stamp_ns)
from tactile_servo.ros.codecs import STAMP_LABEL
from tactile_servo.ros.params import reject_unknown_parameters
from tactile_servo.ros.qos import qos_from_offered
from tactile_servo.spec.run_description import RunDescription

__all__ = ["LockstepFeeder", "ReplayStalled", "STALLED_INPUTS"]

NOT_OUTPUTS = {topics.ROSOUT, topics.PARAMETER_EVENTS, topics.DIAGNOSTICS}  # logs, status
DISCOVERY_TIMEOUT_S = 30.0
# inputs in a row whose answers timed out: the replay cannot go on in lockstep (each such
# input costs the whole answer timeout, so a bag's remaining thousands would take hours; a
# sound replay has none)
STALLED_INPUTS = 20


class ReplayStalled(RuntimeError):
    """:data:`STALLED_INPUTS` inputs in a row lacked their answers."""


class LockstepFeeder:
    def __init__(self, names: list[str], params_file: Path, bag: Path):
        self.bag = bag
        self.context = rclpy.context.Context()
        rclpy.init(args=["replay", "--ros-args", "--params-file", str(params_file)],
                   context=self.context)
        self.nodes: list[Node] = []
        self.feeder: Node | None = None
        # EventsExecutor: spin_once costs ~0.1 ms against ~0.4 ms (shared ros-wheels notes)
        self.executor = EventsExecutor(context=self.context)
        try:
            for name in names:
                node = node_class(name)(context=self.context)
                reject_unknown_parameters(node, qos_declared=True)
                self.nodes.append(node)
            self.feeder = Node("replay_feeder", context=self.context)
            for node in [*self.nodes, self.feeder]:
                self.executor.add_node(node)
            self._connect()
        except BaseException:
            self.close()
            raise

    def _connect(self) -> None:
        subscribed = {s.topic_name: s for n in self.nodes for s in n.subscriptions}
        published = {p.topic_name: p for n in self.nodes for p in n.publishers}
        self.bag_topics = recorded = bag_topics(self.bag)
        self.inputs = sorted(t for t in subscribed if t not in published and t in recorded)
        self.outputs = sorted(t for t in published if t not in NOT_OUTPUTS)
        self.types = {t: recorded[t].type for t in recorded}
        self.publishers = {t: self.feeder.create_publisher(
            message_class(recorded[t].type), t, qos_from_offered(recorded[t].qos))
            for t in self.inputs}
        self.received: dict[str, list[bytes]] = {t: [] for t in self.outputs}
        for t in self.outputs:
            qos = published[t].qos_profile
            self.feeder.create_subscription(
                published[t].msg_type, t, lambda data, t=t: self.received[t].append(data),
                QoSProfile(depth=10000, reliability=qos.reliability, durability=qos.durability),
                raw=True)
        deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
        while not (all(p.get_subscription_count() > 0 for p in self.publishers.values())
                   and all(self.feeder.count_publishers(t) > 0 for t in self.outputs)):
            if time.monotonic() > deadline:
                raise TimeoutError("the replayed nodes and the feeder did not connect")
            self.executor.spin_once(timeout_sec=0.01)

    def run(self, target: Path, description: RunDescription, answer_timeout_s: float,
            progress: bool) -> tuple[dict, dict, dict]:
        """Feed the bag; write ``target`` (the bag with the outputs replaced). Returns the
        recorded and the replayed outputs (deserialised, per topic) and the shortfalls."""
        recorded = {t: [] for t in self.outputs}
        order = _InputOrder(self.bag)
        self.damage: list[BagDamage] = []  # where the bag stops being readable: fed up to there
        for m in read_messages(self.bag, damage=self.damage):
            if m.topic in recorded:
                recorded[m.topic].append(m.data)
            elif m.topic in self.publishers:
                order.check(m)
        answers = _Answers(recorded, self.types)
        writer = BagWriter(target)
        in_bag = self.bag_topics
        for t in sorted({*in_bag, *self.outputs}):
            if t in in_bag:
                writer.add_topic(t, in_bag[t].type, in_bag[t].qos)
            else:  # an output the recording did not have (e.g. a newly enabled one)
                self.types[t] = _type_of(self.nodes, t)
                writer.add_topic(t, self.types[t], [qos_profile()])
        shortfalls: dict[str, int] = {}
        written = {t: 0 for t in self.outputs}
        bar = tqdm(total=sum(in_bag[t].count for t in self.inputs), unit="msg",
                   desc="replay", disable=not progress)
        log_ns = 0

        unanswered = 0  # inputs in a row whose answers timed out

        def settle(expected: dict[str, int]) -> None:
            """Until the outputs have ``expected`` messages (or the timeout); the new ones go
            into the new bag at the current log time."""
            nonlocal unanswered
            deadline = time.monotonic() + answer_timeout_s
            while any(len(self.received[t]) < n for t, n in expected.items()):
                if time.monotonic() > deadline:
                    for t, n in expected.items():
                        if len(self.received[t]) < n:
                            shortfalls[t] = shortfalls.get(t, 0) + 1
                    unanswered += 1
                    if unanswered >= STALLED_INPUTS:
                        raise ReplayStalled(
                            f"{STALLED_INPUTS} inputs in a row lacked the answers the "
                            f"recording had within {answer_timeout_s:g} s each (the nodes stopped "
                            f"answering, or the recording's stamps do not fit its inputs): "
                            f"replay stopped; answers missing {shortfalls}")
                    break
                self.executor.spin_once(timeout_sec=0.002)
            else:
                unanswered = 0
            self.executor.spin_once(timeout_sec=0.0)
            for t in self.outputs:
                for data in self.received[t][written[t]:]:
                    writer.write(t, data, log_ns)
                written[t] = len(self.received[t])

        try:
            for m in read_messages(self.bag):
                if m.topic in recorded:
                    answers.seen(m.topic)
                    continue  # the replayed nodes make these anew
                if m.topic in self.publishers:
                    settle(answers.before(m))
                    self.publishers[m.topic].publish(m.data)
                    bar.update()
                log_ns = m.log_time_ns
                data = m.data
                if m.topic == topics.DESCRIPTION:
                    data = serialize_message(String(data=description.to_yaml()))
                writer.write(m.topic, data, m.log_time_ns)
            settle({t: len(v) for t, v in recorded.items()})
        finally:
            bar.close()
            writer.close()

        def decoded(messages: dict[str, list[bytes]]) -> dict[str, list]:
            return {t: [deserialize_message(d, message_class(self.types[t])) for d in v]
                    for t, v in messages.items()}

        return decoded(recorded), decoded(self.received), shortfalls

    def close(self) -> None:
        """Every node of this context destroyed, the feeder too (its publishers are latched
        where the recording's were: alive, they would keep serving a later reader in this
        process), then the context."""
        self.executor.shutdown()
        for node in reversed(self.nodes):
            close = getattr(node, "close", None)
            if close:
                close()
            node.destroy_node()
        if self.feeder is not None:
            self.feeder.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> "LockstepFeeder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


NUMERIC_RECORD_TYPE = "std_msgs/msg/Float64MultiArray"  # a record whose data[0] is its stamp


def record_stamps_ns(type_name: str, messages: list[bytes]) -> np.ndarray | None:
    """The stamps [ns] of a topic's messages: the leading stamp of stamped types, ``data[0]`` of
    numeric records (:class:`~tactile_servo.ros.codecs.common.NumericRecord`: a dimension label
    that starts with ``stamp_s``); None for messages without one."""
    if leading_stamp(type_name):
        return np.array([stamp_ns(d) for d in messages], dtype=np.int64)
    if type_name != NUMERIC_RECORD_TYPE or not messages:
        return None
    decoded = [deserialize_message(d, message_class(type_name)) for d in messages]
    if not all(m.layout.dim and m.layout.dim[0].label.startswith(STAMP_LABEL + ",") and m.data
               for m in decoded):
        return None
    return np.array([round(m.data[0] * 1e9) for m in decoded], dtype=np.int64)


class _InputOrder:
    """Lockstep feeds an input once the outputs stamped before it have come: a stamped input
    whose stamps go backwards would wait for answers to inputs not yet fed, so such a bag is
    refused (:class:`~tactile_servo.ros.bag.BagError`, naming the topic)."""

    def __init__(self, bag: Path):
        self.bag = bag
        self.latest: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self.stamped: dict[str, bool] = {}

    def check(self, m) -> None:
        self.counts[m.topic] = self.counts.get(m.topic, 0) + 1
        if not self.stamped.setdefault(m.type, leading_stamp(m.type)):
            return
        stamp = stamp_ns(m.data)
        if stamp < self.latest.get(m.topic, -1):
            raise BagError(self.bag, f"the stamps of {m.topic} go backwards at its message "
                           f"{self.counts[m.topic]} ({stamp} ns after "
                           f"{self.latest[m.topic]} ns): a lockstep replay feeds inputs in "
                           f"stamp order")
        self.latest[m.topic] = stamp


class _Answers:
    """How many messages each output must have before an input goes out: those the recording
    has stamped before the input's stamp (outputs carry their input's stamp, or a later one
    within its period: the features a row's), for stamped outputs and inputs; else those
    before it in the recording's file order (which need not be causal across topics: the
    recorder may write an answer before its question)."""

    def __init__(self, recorded: dict[str, list[bytes]], types: dict[str, str]):
        self.stamps = {}
        for t, v in recorded.items():
            stamps = record_stamps_ns(types[t], v) if t in types else None
            if stamps is not None:
                self.stamps[t] = np.sort(stamps)
        self.in_file = {t: 0 for t in recorded}
        self.stamped_inputs: dict[str, bool] = {}

    def seen(self, topic: str) -> None:
        self.in_file[topic] += 1

    def before(self, m) -> dict[str, int]:
        if m.type not in self.stamped_inputs:
            self.stamped_inputs[m.type] = leading_stamp(m.type)
        if not self.stamped_inputs[m.type]:
            return dict(self.in_file)
        s = stamp_ns(m.data)
        return {t: int(np.searchsorted(self.stamps[t], s, side="left")) if t in self.stamps
                else n for t, n in self.in_file.items()}


def _type_of(nodes: list[Node], topic: str) -> str:
    """``pkg/msg/Type`` of a topic one of ``nodes`` publishes (one the bag does not have)."""
    for node in nodes:
        for p in node.publishers:
            if p.topic_name == topic:
                cls = p.msg_type
                return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"
    raise KeyError(topic)
