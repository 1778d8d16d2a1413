"""bag_replay: a bag played into a recorder gives the same messages back."""
import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2

from tactile_servo.ros.bag import BagWriter, bag_topics, message_class, qos_profile, read_messages
from tactile_servo.ros.codecs import image_32fc1, to_time
from tactile_servo.run.processes import NodeProcess, wait_until

QOS = {"reliable": [qos_profile()], "latched": [qos_profile(durability="transient_local")],
       "best_effort": [qos_profile(reliability="best_effort")]}


def synthetic_bag(folder, n=40, period_s=0.01):
    """Frames, latched layout, best-effort odometry and /clock, ``period_s`` apart."""
    w = BagWriter(folder)
    w.add_topic("/skin/layout", "sensor_msgs/msg/PointCloud2", QOS["latched"])
    w.add_topic("/skin/frame", "sensor_msgs/msg/Image", QOS["reliable"])
    w.add_topic("/tactile/features", "nav_msgs/msg/Odometry", QOS["best_effort"])
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock", QOS["reliable"])
    cloud = PointCloud2(height=1, width=3, point_step=4, row_step=12, data=bytes(range(12)))
    w.write("/skin/layout", serialize_message(cloud), 1)
    rng = np.random.default_rng(3)
    for k in range(n):
        t = 1.0 + k * period_s
        ns = int(round(t * 1e9))
        img = image_32fc1(rng.random((4, 5)).astype(np.float32))
        img.header.stamp = to_time(t)
        w.write("/clock", serialize_message(Clock(clock=to_time(t))), ns)
        w.write("/skin/frame", serialize_message(img), ns)
        odo = Odometry()
        odo.header.stamp = to_time(t)
        odo.pose.pose.position.x = float(k)
        w.write("/tactile/features", serialize_message(odo), ns + 1000)
    w.close()
    return folder


def by_topic(bag) -> dict[str, list]:
    """Each topic's messages, deserialised: the middleware may pad a message's CDR to 4 bytes
    (the encapsulation header says so), so equal messages need not be equal bytes."""
    out: dict[str, list] = {}
    for m in read_messages(bag):
        out.setdefault(m.topic, []).append(deserialize_message(m.data, message_class(m.type)))
    return out


def replay_into_recorder(tmp_path, bag, rate, topics):
    copy = tmp_path / "replayed"
    with NodeProcess("bag_recorder", overrides={"output_dir": str(copy), "topics": topics},
                     log_path=tmp_path / "recorder.log") as recorder:
        player = NodeProcess("bag_replay", overrides={
            "bag": str(bag), "rate": rate, "wait_for_subscribers": topics},
            log_path=tmp_path / "replay.log")
        assert player.wait(timeout=120) == 0, player.output()
        recorder.stop()
    return copy


@pytest.mark.parametrize("rate", [1.0, 0.0])
def test_replay_then_record_gives_the_same_messages(tmp_path, rate):
    """Content and order on every topic (ROS orders messages per topic, not across topics),
    the recorded QoS kept (a latched topic stays latched, best effort stays best effort), read
    back with the project's reader and with rosbags."""
    from rosbags.highlevel import AnyReader

    bag = synthetic_bag(tmp_path / "original")
    topics = sorted(bag_topics(bag))
    copy = replay_into_recorder(tmp_path, bag, rate, topics)
    assert by_topic(copy) == by_topic(bag)
    recorded = bag_topics(copy)
    assert recorded["/skin/layout"].qos[0]["durability"] == "transient_local"
    assert recorded["/tactile/features"].qos[0]["reliability"] == "best_effort"
    assert recorded["/skin/frame"].qos[0]["reliability"] == "reliable"
    with AnyReader([copy]) as reader:
        frames = [reader.deserialize(raw, c.msgtype) for c, _, raw in
                  reader.messages([c for c in reader.connections if c.topic == "/skin/frame"])]
    assert len(frames) == 40 and frames[0].encoding == "32FC1"


def test_replay_selects_remaps_and_skips(tmp_path):
    bag = synthetic_bag(tmp_path / "original", n=20)
    copy = tmp_path / "replayed"
    with NodeProcess("bag_recorder", overrides={"output_dir": str(copy),
                                                "topics": ["/skin/frame_again"]},
                     log_path=tmp_path / "recorder.log") as recorder:
        player = NodeProcess("bag_replay", overrides={
            "bag": str(bag), "rate": 0.0, "topics": ["/skin/frame"],
            "remap": ["/skin/frame:=/skin/frame_again"], "start_offset_s": 0.1 - 1e-4,
            "wait_for_subscribers": ["/skin/frame"]}, log_path=tmp_path / "replay.log")
        assert player.wait(timeout=120) == 0, player.output()
        recorder.stop()
    got = by_topic(copy)
    assert list(got) == ["/skin/frame_again"]
    # from 0.1 s after the first played message (frames 10 ms apart)
    frames = by_topic(bag)["/skin/frame"]
    assert got["/skin/frame_again"] == frames[10:]


def test_replay_refuses_a_missing_bag_naming_the_parameter(tmp_path):
    proc = NodeProcess("bag_replay", overrides={"bag": str(tmp_path / "none")},
                       log_path=tmp_path / "replay.log")
    assert proc.wait(timeout=30) == 2
    assert "'bag'" in proc.output()


def test_replay_loops_and_publishes_clock_from_the_log_time(tmp_path):
    """``loop`` plays the bag again from the offset; ``clock_hz`` publishes /clock at that rate
    from the bag's log time, within the bag's time span."""
    bag = synthetic_bag(tmp_path / "original", n=20)  # frames at 1.00-1.19 s
    copy = tmp_path / "replayed"
    with NodeProcess("bag_recorder", overrides={"output_dir": str(copy),
                                                "topics": ["/skin/frame", "/clock"]},
                     log_path=tmp_path / "recorder.log") as recorder:
        with NodeProcess("bag_replay", overrides={
                "bag": str(bag), "topics": ["/skin/frame"], "loop": True, "clock_hz": 100.0,
                "wait_for_subscribers": ["/skin/frame", "/clock"]},
                log_path=tmp_path / "replay.log") as player:
            frames = []

            def looped():
                frames[:] = [m for m in read_messages_so_far(copy) if m.topic == "/skin/frame"]
                return len(frames) > 45 or player.poll() is not None

            assert wait_until(looped, 60.0), player.output()
            player.stop()
        recorder.stop()
    got = by_topic(copy)
    original = by_topic(bag)["/skin/frame"]
    assert len(got["/skin/frame"]) > 40
    assert got["/skin/frame"][:40] == original + original  # twice, in order
    clock = [c.clock.sec + 1e-9 * c.clock.nanosec for c in got["/clock"]]
    assert len(clock) > 30 and all(1.0 - 1e-9 <= t <= 1.19 + 1e-9 for t in clock)
    steps = np.diff(clock)
    assert np.allclose(steps[steps > 0], 0.01, atol=1e-9)  # 100 Hz within each pass


def read_messages_so_far(bag):
    """What a running recorder has flushed (it flushes every second)."""
    try:
        return list(read_messages(bag))
    except FileNotFoundError:
        return []


def test_a_bag_written_by_rosbags_plays_into_the_recorder_message_for_message(tmp_path):
    """Not only our bags: a rosbag2 MCAP folder written by the independent ``rosbags`` writer
    (its own CDR serialiser, metadata and schemas) plays, and what is recorded reads back as
    the messages rosbags wrote."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    bag = tmp_path / "rosbags_bag"
    written = []
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/sim/contact_truth", "nav_msgs/msg/Odometry",
                                     typestore=store)
        for k in range(30):
            header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
                sec=1, nanosec=10_000_000 * k), frame_id="forearm_skin")
            pose = T["geometry_msgs/msg/PoseWithCovariance"](
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=0.13 + 1e-3 * k, y=0.0, z=0.0),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
                covariance=np.zeros(36))
            twist = T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](
                    linear=T["geometry_msgs/msg/Vector3"](x=0.01 * k, y=0.0, z=0.0),
                    angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
                covariance=np.zeros(36))
            msg = T["nav_msgs/msg/Odometry"](header=header, child_frame_id="bottle_contact",
                                             pose=pose, twist=twist)
            writer.write(conn, 1_000_000_000 + 10_000_000 * k,
                         bytes(store.serialize_cdr(msg, msg.__msgtype__)))
            written.append((0.13 + 1e-3 * k, 0.01 * k))
    copy = replay_into_recorder(tmp_path, bag, 0.0, ["/sim/contact_truth"])
    got = [(m.pose.pose.position.x, m.twist.twist.linear.x)
           for m in by_topic(copy)["/sim/contact_truth"]]
    assert got == written


def test_message_differences_count_equal_messages_and_name_the_fields_that_differ():
    from tactile_servo.tools.replay import message_differences

    same, moved, nan = Odometry(), Odometry(), Odometry()
    moved.pose.pose.position.x = 0.5
    nan.twist.twist.linear.x = float("nan")
    d = message_differences([same, same, same], [same, moved, nan])
    assert d["recorded"] == d["replayed"] == 3 and d["equal"] == 1
    assert list(d["max_abs_difference"]) == ["twist.twist.linear.x", "pose.pose.position.x"]
    assert d["max_abs_difference"]["pose.pose.position.x"] == 0.5
    assert message_differences([same], [])["replayed"] == 0


@pytest.mark.parametrize("rate", [0.5, 2.0])
def test_replay_at_another_rate_keeps_the_times_and_the_clock(tmp_path, rate):
    """At ``rate`` r the bag's content and the /clock it publishes (``clock_hz``) carry the
    log times unchanged (sim time then runs r times as fast as the wall clock, as with
    ``ros2 bag play --rate r --clock``). The pacing itself, 1/r times as far apart as logged,
    is the schedule's (tactile_servo.ros.playback, test/core/test_playback.py), which the node
    publishes on: a wall clock cannot be asserted on without a bound a loaded machine breaks."""
    bag = synthetic_bag(tmp_path / "original", n=50, period_s=0.02)  # log times 1.00-1.98 s
    copy = tmp_path / "replayed"
    topics = ["/skin/frame", "/clock"]
    with NodeProcess("bag_recorder", overrides={"output_dir": str(copy), "topics": topics},
                     log_path=tmp_path / "recorder.log") as recorder:
        player = NodeProcess("bag_replay", overrides={
            "bag": str(bag), "rate": rate, "topics": ["/skin/frame"], "clock_hz": 50.0,
            "wait_for_subscribers": topics}, log_path=tmp_path / "replay.log")
        assert player.wait(timeout=120) == 0, player.output()
        recorder.stop()
    got = by_topic(copy)
    assert got["/skin/frame"] == by_topic(bag)["/skin/frame"]  # every frame, stamps as logged
    clock = [c.clock.sec * 10**9 + c.clock.nanosec for c in got["/clock"]]
    # /clock from the first played message's log time, every 20 ms of log time: not scaled
    assert clock == [10**9 + 20_000_000 * k for k in range(50)]
