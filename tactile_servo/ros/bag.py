"""ROS 2 bags as MCAP in a rosbag2 folder: writing raw CDR, reading back, repairing (no rclpy).

A bag is a folder with ``bag_0.mcap`` and a rosbag2 ``metadata.yaml``, written as rosbag2's MCAP
storage writes them in Jazzy, so ``ros2 bag info/play``, Foxglove, the ``rosbags`` library and
the ``mcap_ros2`` decoder read it:

* MCAP profile ``ros2``; one schema per message type (``ros2msg``, the full definition with its
  dependencies); messages are the CDR bytes as received;
* channel metadata ``offered_qos_profiles`` (YAML) and ``topic_type_hash`` (``RIHS01_...``);
* ``metadata.yaml`` version 9: the same QoS profiles (a list) and ``type_description_hash`` per
  topic, counts, times, files, ``custom_data``, ``ros_distro``. (``rosbags`` yields a channel's
  messages only when the two QoS descriptions agree.)
 :class:`BagWriter` flushes a chunk at least every ``flush_period_s``: a recorder
killed with SIGKILL leaves a file readable up to its last flush (``read_messages`` reads such a
file to its last complete record; :func:`repair_bag` rewrites it with summary and metadata).
"""
from __future__ import annotations

import importlib
import os
import re
import struct
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import yaml
from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import CompressionType, Writer

from tactile_servo.core.errors import InputError

__all__ = ["DRAIN_LIMIT_S", "MCAP_MAGIC", "BagError", "BagDamage", "metadata_counts",
           "qos_profile", "message_class", "leading_stamp", "stamp_ns", "message_definition",
           "BagWriter", "BagMessage", "BagTopic", "read_messages", "bag_files", "bag_topics",
           "repair_bag", "write_metadata", "qos_yaml", "qos_from_yaml"]

# the longest a stopping recorder serves its backlog (tactile_servo.ros.node_main.drain): behind
# its topics on a loaded machine, it writes every message it was sent before it closes
DRAIN_LIMIT_S = 30.0

MCAP_NAME = "bag_0.mcap"
_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string", "wstring"}
_SEPARATOR = "=" * 80


def _share_dirs() -> list[Path]:
    """``share/`` of the ament prefixes, then of this Python's (where the ROS wheels put it)."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [Path(p) / "share" for p in [*prefixes, sys.prefix]]


def _msg_file(package: str, name: str) -> Path:
    for share in _share_dirs():
        path = share / package / "msg" / f"{name}.msg"
        if path.is_file():
            return path
    raise FileNotFoundError(f"no definition of {package}/msg/{name} under AMENT_PREFIX_PATH or "
                            f"{sys.prefix}")


def _dependencies(package: str, text: str) -> list[tuple[str, str]]:
    """Nested message types of a .msg text, as (package, name)."""
    deps = []
    for raw in text.splitlines():
        parts = raw.split("#", 1)[0].split()
        if len(parts) < 2 or "=" in parts[1] or (len(parts) > 2 and parts[2].startswith("=")):
            continue  # blank, or a constant (always of a primitive type)
        base = re.sub(r"<=\d+$", "", re.sub(r"\[[^\]]*\]$", "", parts[0]))
        if base not in _PRIMITIVES:
            pkg, _, name = base.rpartition("/")
            deps.append((pkg or package, name))
    return deps


def message_class(type_name: str) -> type:
    """The installed Python class of ``pkg/msg/Type`` (ImportError or AttributeError if the
    type is not installed)."""
    package, _, name = type_name.replace("/msg/", "/").partition("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def leading_stamp(type_name: str) -> bool:
    """Whether messages of the type begin with a ``builtin_interfaces/Time`` (a
    ``std_msgs/Header`` first, or a ``rosgraph_msgs/Clock``): :func:`stamp_ns` reads it."""
    fields = list(message_class(type_name).get_fields_and_field_types().values())
    return bool(fields) and fields[0] in ("std_msgs/Header", "builtin_interfaces/Time")


def stamp_ns(data: bytes) -> int:
    """The leading stamp of a CDR message (see :func:`leading_stamp`) in ns, read from the
    bytes: sec (int32) and nanosec (uint32) right after the 4-byte encapsulation header, whose
    second byte says the byte order (odd: little endian)."""
    sec, nsec = struct.unpack_from("<iI" if data[1] & 1 else ">iI", data, 4)
    return sec * 1_000_000_000 + nsec


def message_definition(type_name: str, text: str | None = None) -> str:
    """The concatenated ``ros2msg`` definition of ``pkg/msg/Type`` (as rosbag2 stores it): its
    own text, then every nested type once as ``=====...\\nMSG: pkg/Type\\n<text>``. ``text``:
    the type's own ``.msg`` text, for a type that is not installed (its nested ones must be)."""
    package, _, name = type_name.replace("/msg/", "/").partition("/")
    root = text if text is not None else _msg_file(package, name).read_text()
    parts, seen, todo = [root.rstrip("\n")], set(), _dependencies(package, root)
    while todo:
        pkg, dep = todo.pop(0)
        if (pkg, dep) in seen:
            continue
        seen.add((pkg, dep))
        text = _msg_file(pkg, dep).read_text()
        parts.append(f"{_SEPARATOR}\nMSG: {pkg}/{dep}\n{text.rstrip(chr(10))}")
        todo.extend(_dependencies(pkg, text))
    return "\n".join(parts) + "\n"


QosProfiles = list  # offered QoS profiles, rosbag2 v9 form: [{"history": "keep_last", ...}]
_INFINITE = {"sec": 2147483647, "nsec": 4294967295}  # what rosbag2 writes for "no deadline"


def qos_profile(reliability: str = "reliable", durability: str = "volatile",
                depth: int = 100) -> dict:
    """One offered QoS profile in rosbag2's form, every key (readers such as ``rosbags``
    require them all), for topics a tool writes itself."""
    return {"history": "keep_last", "depth": depth, "reliability": reliability,
            "durability": durability, "deadline": dict(_INFINITE), "lifespan": dict(_INFINITE),
            "liveliness": "automatic", "liveliness_lease_duration": dict(_INFINITE),
            "avoid_ros_namespace_conventions": False}


@dataclass
class _Topic:
    type: str
    channel_id: int
    qos: QosProfiles
    type_hash: str
    count: int = 0


@dataclass
class BagWriter:
    """Appends raw CDR messages to ``folder/bag_0.mcap``; :meth:`close` writes the summary and
    ``metadata.yaml``."""

    folder: Path
    flush_period_s: float = 1.0
    topics: dict[str, _Topic] = field(default_factory=dict)
    clock: Callable[[], float] = time.monotonic  # what flush_period_s is measured on [s]

    def __post_init__(self):
        self.folder = Path(self.folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        if (self.folder / MCAP_NAME).exists():
            raise FileExistsError(f"{self.folder / MCAP_NAME} exists already")
        self._file = open(self.folder / MCAP_NAME, "wb")
        # small chunks, flushed on a timer: a crash loses at most flush_period_s
        self._writer = Writer(self._file, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="tactile_servo")
        self._last_flush = self.clock()
        self.first_ns: int | None = None
        self.last_ns = 0
        self._schemas: dict[str, int] = {}  # one schema per message type

    def add_topic(self, topic: str, type_name: str, qos: QosProfiles = (),
                  type_hash: str = "", definition: str | None = None) -> None:
        """A channel for ``topic`` with its publishers' QoS profiles and the type's hash;
        ``definition``: the type's ``ros2msg`` schema, for a type that is not installed."""
        if topic in self.topics:
            return
        if type_name not in self._schemas:
            text = definition if definition is not None else message_definition(type_name)
            self._schemas[type_name] = self._writer.register_schema(type_name, "ros2msg",
                                                                    text.encode())
        qos = [dict(q) for q in qos]
        metadata = {"offered_qos_profiles": qos_yaml(qos), "topic_type_hash": type_hash}
        channel = self._writer.register_channel(topic, "cdr", self._schemas[type_name], metadata)
        self.topics[topic] = _Topic(type_name, channel, qos, type_hash)

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """One message: ``log_time_ns`` on the recorder's clock, ``publish_time_ns`` when its
        writer sent it (None: the log time)."""
        t = self.topics[topic]
        publish = log_time_ns if publish_time_ns is None else publish_time_ns
        self._writer.add_message(t.channel_id, log_time=log_time_ns, data=bytes(data),
                                 publish_time=publish, sequence=t.count)
        t.count += 1
        self.first_ns = log_time_ns if self.first_ns is None else min(self.first_ns, log_time_ns)
        self.last_ns = max(self.last_ns, log_time_ns)
        if self.clock() - self._last_flush >= self.flush_period_s:
            self.flush()

    def flush(self) -> None:
        self._writer.flush()
        self._last_flush = self.clock()

    def close(self) -> None:
        if self._file.closed:
            return
        self._writer.finish()
        self._file.close()
        write_metadata(self.folder, self.topics, self.first_ns or 0, self.last_ns)


def qos_yaml(qos: QosProfiles) -> str:
    """The channel metadata's ``offered_qos_profiles``: the profiles as a YAML list."""
    return yaml.safe_dump(list(qos), sort_keys=False).strip() if qos else ""


def qos_from_yaml(text: str) -> QosProfiles:
    return list(yaml.safe_load(text) or []) if text else []


def write_metadata(folder: Path, topics: dict[str, _Topic], first_ns: int, last_ns: int) -> None:
    """A rosbag2 ``metadata.yaml`` (version 9, storage mcap) for ``folder/bag_0.mcap``."""
    total = sum(t.count for t in topics.values())
    duration = max(0, last_ns - first_ns)
    info = {"rosbag2_bagfile_information": {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": first_ns},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": name, "type": t.type, "serialization_format": "cdr",
                                "offered_qos_profiles": list(t.qos),
                                "type_description_hash": t.type_hash},
             "message_count": t.count}
            for name, t in sorted(topics.items())],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [MCAP_NAME],
        "files": [{"path": MCAP_NAME, "starting_time": {"nanoseconds_since_epoch": first_ns},
                   "duration": {"nanoseconds": duration}, "message_count": total}],
        "custom_data": {},
        "ros_distro": "jazzy",
    }}
    (Path(folder) / "metadata.yaml").write_text(yaml.safe_dump(info, sort_keys=False))


@dataclass(frozen=True)
class BagMessage:
    topic: str
    type: str
    log_time_ns: int
    data: bytes
    channel_metadata: dict  # offered_qos_profiles, topic_type_hash (as written)
    # when its writer sent it (the DDS source timestamp, system clock) where the recorder had
    # it, else the log time (MCAP's publish_time, as rosbag2 writes it)
    publish_time_ns: int = 0


def bag_files(folder_or_file: str | Path) -> list[Path]:
    """The MCAP files of a bag: a file as is; a rosbag2 folder's files in the order its
    ``metadata.yaml`` lists them (a split recording has several), else its ``*.mcap``."""
    path = Path(folder_or_file)
    if not path.is_dir():
        return [path]
    meta = path / "metadata.yaml"
    if meta.is_file():
        info = (yaml.safe_load(meta.read_text()) or {}).get("rosbag2_bagfile_information", {})
        files = [path / f for f in info.get("relative_file_paths", [])]
        if files and all(f.is_file() for f in files):
            return files
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"{path}: no .mcap file")
    return files


@dataclass(frozen=True)
class BagTopic:
    type: str
    qos: QosProfiles  # the recorded publishers' profiles
    count: int


def bag_topics(folder_or_file: str | Path) -> dict[str, BagTopic]:
    """Every topic of a bag with its type, recorded QoS and message count: from the files'
    summaries, or by reading a file without one (a killed recording)."""
    topics: dict[str, BagTopic] = {}

    def add(topic: str, type_name: str, metadata: dict, count: int) -> None:
        old = topics.get(topic)
        qos = old.qos if old else qos_from_yaml(metadata.get("offered_qos_profiles", ""))
        topics[topic] = BagTopic(type_name, qos, (old.count if old else 0) + count)

    for path in bag_files(folder_or_file):
        with open(path, "rb") as f:
            try:
                summary = make_reader(f).get_summary()
            except Exception:  # noqa: BLE001 - an unsound summary: read the records instead
                summary = None
        if summary is not None and summary.statistics is not None:
            counts = summary.statistics.channel_message_counts
            for cid, channel in summary.channels.items():
                add(channel.topic, summary.schemas[channel.schema_id].name,
                    dict(channel.metadata), counts.get(cid, 0))
            continue
        for m in _read_file(path, False, None):
            add(m.topic, m.type, m.channel_metadata, 1)
    return topics


MCAP_MAGIC = b"\x89MCAP0\r\n"  # the first (and last) 8 bytes of every MCAP file


class BagError(InputError):
    """A file that is not a recording at all (refused in one line: nothing in it to read)."""

    def __init__(self, path: str | Path, reason: str):
        super().__init__(str(path), reason)


@dataclass(frozen=True)
class BagDamage:
    """Where a bag stops being readable: its file, the byte offset, why, and how many messages
    of that file were read before."""

    file: str
    offset: int
    reason: str
    messages: int

    def text(self) -> str:
        return (f"{Path(self.file).name} is unreadable from byte {self.offset} on "
                f"({self.reason}); {self.messages} messages read before")


def metadata_counts(folder: str | Path) -> dict[str, int] | None:
    """Each topic's message count as the bag's ``metadata.yaml`` gives it (None: no readable
    metadata, e.g. a bare .mcap file or a recorder that died before writing it)."""
    meta = Path(folder) / "metadata.yaml"
    if not meta.is_file():
        return None
    try:
        info = (yaml.safe_load(meta.read_text()) or {}).get("rosbag2_bagfile_information", {})
        return {t["topic_metadata"]["name"]: int(t["message_count"])
                for t in info.get("topics_with_message_count", [])}
    except (yaml.YAMLError, AttributeError, KeyError, TypeError, ValueError):
        return None


def read_messages(folder_or_file: str | Path, log_time_order: bool = False,
                  damage: list[BagDamage] | None = None) -> Iterator[BagMessage]:
    """Every message of a bag, in file order (default: read as it streams, up to the last
    sound record, so a file whose writer was killed reads to where it died) or, with
    ``log_time_order``, by log time within each file (needs the file's summary: a file without
    one is read in file order). A file whose first bytes are not MCAP's is no recording
    (:class:`BagError`); where a file stops being readable (a truncated tail, a chunk whose
    checksum fails, a record that does not parse) reading it stops, and ``damage`` (if given)
    gets a :class:`BagDamage`."""
    for path in bag_files(folder_or_file):
        yield from _read_file(path, log_time_order, damage)


def _read_file(path: Path, log_time_order: bool,
               damage: list[BagDamage] | None) -> Iterator[BagMessage]:
    with open(path, "rb") as f:
        head = f.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC[:len(head)]:
            raise BagError(path, "not an MCAP recording (its first bytes are not MCAP's magic)")
        if len(head) < len(MCAP_MAGIC):  # a writer killed before its first flush
            if damage is not None:
                damage.append(BagDamage(str(path), len(head), "it ends inside MCAP's magic", 0))
            return
        f.seek(0)
        count = 0
        try:
            reader = None
            if log_time_order:
                try:
                    # checksums checked: a damaged chunk can decompress into garbage (the
                    # rest of its buffer undefined) that parses differently on every read
                    reader = make_reader(f, validate_crcs=True)
                    if reader.get_summary() is None:
                        reader = None
                except Exception:  # noqa: BLE001 - no usable summary: stream it
                    reader = None
                if reader is None:
                    f.seek(0)
            # file order: log-time order would read to the end before yielding anything
            messages = (reader.iter_messages(log_time_order=True) if reader is not None else
                        NonSeekingReader(f, validate_crcs=True).iter_messages(
                            log_time_order=False))
            for schema, channel, message in messages:
                yield BagMessage(channel.topic, schema.name, message.log_time, message.data,
                                 dict(channel.metadata), message.publish_time)
                count += 1
        # any error of the parser (its own, a checksum, a decompressor's, a record that points
        # nowhere) means the file is unsound from here: the consumer's errors are raised at its
        # own yield, not here
        except Exception as exc:  # noqa: BLE001
            if damage is not None:
                damage.append(BagDamage(str(path), f.tell(), f"{type(exc).__name__}: "
                                        f"{str(exc)[:120]}", count))


def repair_bag(folder: str | Path) -> int:
    """Rewrite a bag whose recorder died (no summary, no metadata.yaml) with both; returns the
    number of messages kept."""
    folder = Path(folder)
    broken = folder / (MCAP_NAME + ".broken")
    (folder / MCAP_NAME).rename(broken)
    writer = BagWriter(folder)
    n = 0
    for m in read_messages(broken):
        if m.topic not in writer.topics:  # parsing the QoS YAML per message took 0.3 ms
            writer.add_topic(m.topic, m.type,
                             qos_from_yaml(m.channel_metadata.get("offered_qos_profiles", "")),
                             m.channel_metadata.get("topic_type_hash", ""))
        writer.write(m.topic, m.data, m.log_time_ns, m.publish_time_ns)
        n += 1
    writer.close()
    broken.unlink()
    return n
