"""The project's QoS profiles, and QoS as rosbag2 records it (metadata version 9) and back.

:func:`reliable` and :func:`latched` are what every node publishes and subscribes with (reliable:
lockstep and recording lose nothing; latched: the layouts and descriptions reach late readers).
They are new objects on every call: rclpy applies a node's ``qos_overrides`` to the profile it is
given, so a shared one would carry one node's override into the next (in one process).
The recorder writes a topic's publishers' profiles (:func:`offered_qos_profiles`), the replay
publishes with them (:func:`qos_from_offered`)."""
from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

__all__ = ["reliable", "latched", "offered_qos_profiles", "type_hash", "qos_from_offered",
           "matching_qos"]


def reliable(depth: int = 100) -> QoSProfile:
    """Reliable, volatile, keep last ``depth``."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE)


def latched() -> QoSProfile:
    """Reliable, transient local, the last message kept for readers that come later."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _duration(d) -> dict:
    sec, nsec = divmod(int(d.nanoseconds), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def offered_qos_profiles(infos) -> list[dict]:
    """The publishers' QoS profiles (``TopicEndpointInfo``) as rosbag2 writes them."""
    return [{"history": q.history.name.lower(), "depth": int(q.depth),
             "reliability": q.reliability.name.lower(),
             "durability": q.durability.name.lower(), "deadline": _duration(q.deadline),
             "lifespan": _duration(q.lifespan), "liveliness": q.liveliness.name.lower(),
             "liveliness_lease_duration": _duration(q.liveliness_lease_duration),
             "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions)}
            for q in (i.qos_profile for i in infos)]


def type_hash(infos) -> str:
    """``RIHS01_...`` of the topic's type, as the publishers announce it ('' if none does)."""
    for i in infos:
        text = str(i.topic_type_hash)
        if text.startswith("RIHS"):
            return text
    return ""


def _policy(enum, value, default):
    if isinstance(value, int):  # rosbag2 before Jazzy wrote the enums' numbers
        try:
            return enum(value)
        except ValueError:
            return default
    name = str(value or "").upper()
    return enum[name] if name in enum.__members__ else default


def _from_duration(d) -> Duration | None:
    """A recorded duration; None for unset (0) or infinite (rosbag2 writes the largest
    seconds; rclpy's infinite reads back as ~9.2e9 s)."""
    if not isinstance(d, dict):
        return None
    sec, nsec = int(d.get("sec", 0)), int(d.get("nsec", 0))
    if (sec, nsec) == (0, 0) or sec >= 2**31 - 1:
        return None
    return Duration(seconds=sec, nanoseconds=nsec)


def qos_from_offered(profiles: list[dict], depth: int = 100) -> QoSProfile:
    """A publisher profile that every recorded publisher's subscribers accept: reliable
    unless a recorded publisher was best effort, transient local if every one was (latched
    topics stay latched), keep-last ``depth`` (recorded depths are often 0: the graph does
    not report them). Deadline, lifespan and liveliness of the first profile."""
    if not profiles:
        return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
    reliability = [_policy(ReliabilityPolicy, p.get("reliability"), ReliabilityPolicy.RELIABLE)
                   for p in profiles]
    durability = [_policy(DurabilityPolicy, p.get("durability"), DurabilityPolicy.VOLATILE)
                  for p in profiles]
    first = profiles[0]
    profile = QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=max(depth, int(first.get("depth") or 0)),
        reliability=ReliabilityPolicy.BEST_EFFORT if ReliabilityPolicy.BEST_EFFORT in
        reliability else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if all(
            d == DurabilityPolicy.TRANSIENT_LOCAL for d in durability)
        else DurabilityPolicy.VOLATILE,
        liveliness=_policy(LivelinessPolicy, first.get("liveliness"),
                           LivelinessPolicy.SYSTEM_DEFAULT))
    for name in ("deadline", "lifespan", "liveliness_lease_duration"):
        d = _from_duration(first.get(name))
        if d is not None:
            setattr(profile, name, d)
    return profile


def matching_qos(infos, depth: int = 1000) -> QoSProfile:
    """A subscription QoS that matches a topic's publishers (``TopicEndpointInfo``): best
    effort if any publisher is, transient local if all are (latched topics arrive)."""
    best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
    latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    # explicit depth: a profile copied from the publisher info has depth 0 (notes)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                      else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)
