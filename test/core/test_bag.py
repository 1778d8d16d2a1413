"""MCAP bags in rosbag2 folders: definitions, reading back, rosbags, crash recovery."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from sensor_msgs.msg import Image, JointState

from tactile_servo.ros.bag import BagWriter, message_definition, read_messages, repair_bag
from tactile_servo.ros.codecs import image_32fc1, to_time


def test_definitions_include_every_nested_type_once():
    text = message_definition("sensor_msgs/msg/Image")
    assert text.startswith("# This message contains an uncompressed image") or "uint32 height" in text
    assert text.count("MSG: std_msgs/Header") == 1 and "MSG: builtin_interfaces/Time" in text


def write_some(folder, n=50, close=True):
    writer = BagWriter(folder, flush_period_s=1e9)
    writer.add_topic("/skin/frame", "sensor_msgs/msg/Image")
    writer.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    for k in range(n):
        img = image_32fc1(np.full((45, 16), k, dtype=np.float32))
        img.header.stamp = to_time(k / 300)
        writer.write("/skin/frame", serialize_message(img), k * 3_333_333)
        js = JointState(name=["elbow"], position=[0.1 * k])
        writer.write("/joint_states", serialize_message(js), k * 3_333_333)
    if close:
        writer.close()
    return writer


def test_bag_reads_back_with_rosbags_and_our_reader(tmp_path):
    write_some(tmp_path / "bag")
    with Reader(tmp_path / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {"/skin/frame": 50, "/joint_states": 50}
        assert sum(1 for _ in reader.messages()) == 100
    msgs = [m for m in read_messages(tmp_path / "bag") if m.topic == "/skin/frame"]
    img = deserialize_message(msgs[7].data, Image)
    assert img.height == 45 and np.frombuffer(bytes(img.data), np.float32)[0] == 7.0


def test_a_killed_writer_leaves_everything_up_to_its_last_flush(tmp_path):
    writer = write_some(tmp_path / "bag", n=30, close=False)
    writer.flush()  # what the timer does every second
    for k in range(5):  # written after the last flush: may be lost
        writer.write("/joint_states", serialize_message(JointState()), (30 + k) * 3_333_333)
    # no close(): as after SIGKILL. The file has no summary and there is no metadata.yaml.
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    got = list(read_messages(tmp_path / "bag"))
    assert len(got) >= 60
    assert repair_bag(tmp_path / "bag") == len(got)
    with Reader(tmp_path / "bag") as reader:
        assert sum(c.msgcount for c in reader.connections) == len(got)


def test_the_writer_flushes_once_its_flush_period_has_passed(tmp_path):
    """On its clock (here a fake one): nothing reaches the file before the period is over, all
    that was written by then after it."""
    now = [0.0]
    writer = BagWriter(tmp_path / "bag", flush_period_s=1.0, clock=lambda: now[0])
    writer.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    data = serialize_message(JointState(name=["elbow"], position=[0.1]))
    for k in range(10):
        now[0] = 0.1 * k  # 0 .. 0.9 s: within the period
        writer.write("/joint_states", data, k)
    assert list(read_messages(tmp_path / "bag")) == []  # no chunk on disk yet
    now[0] = 1.0
    writer.write("/joint_states", data, 10)  # the period is over: this write flushes
    assert [m.log_time_ns for m in read_messages(tmp_path / "bag")] == list(range(11))
    writer.close()


def test_writer_refuses_to_overwrite(tmp_path):
    write_some(tmp_path / "bag", n=1)
    with pytest.raises(FileExistsError):
        BagWriter(tmp_path / "bag")


def test_a_file_that_is_no_recording_is_refused_naming_it(tmp_path):
    from tactile_servo.ros.bag import BagError

    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "bag_0.mcap").write_bytes(np.random.default_rng(3).bytes(100_000))
    with pytest.raises(BagError, match="bag_0.mcap.*not an MCAP recording"):
        list(read_messages(tmp_path / "bag"))


def test_a_damaged_file_reads_up_to_the_damage_and_says_where(tmp_path):
    """A flipped byte in a chunk fails its checksum: the messages before it are read, the
    damage names the file and the offset; a sound file reports none."""
    from mcap.reader import make_reader

    from tactile_servo.ros.bag import metadata_counts

    writer = BagWriter(tmp_path / "bag", flush_period_s=1e9)
    writer.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    for k in range(60):
        writer.write("/joint_states", serialize_message(JointState(position=[0.1 * k])), k)
        if k % 20 == 19:
            writer.flush()  # three chunks
    writer.close()
    damage = []
    assert len(list(read_messages(tmp_path / "bag", damage=damage))) == 60 and damage == []
    assert metadata_counts(tmp_path / "bag") == {"/joint_states": 60}
    path = tmp_path / "bag" / "bag_0.mcap"
    with open(path, "rb") as f:
        second = make_reader(f).get_summary().chunk_indexes[1]
    data = bytearray(path.read_bytes())
    data[second.chunk_start_offset + second.chunk_length // 2] ^= 0xFF  # its compressed records
    path.write_bytes(bytes(data))
    got = list(read_messages(tmp_path / "bag", damage=damage))
    assert 0 < len(got) < 60 and [m.log_time_ns for m in got] == list(range(len(got)))
    assert len(damage) == 1 and damage[0].messages == len(got)
    assert damage[0].file.endswith("bag_0.mcap") and damage[0].offset > 0
    for order in (False, True):  # in log-time order through the summary, the same rule
        damage = []
        n = len(list(read_messages(tmp_path / "bag", log_time_order=order, damage=damage)))
        assert n < 60 and len(damage) == 1
