"""The live view: FK for /tf, the scene messages, and the Foxglove bridge spoken to by a client."""
import json
import re
import struct
import time

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Image, JointState
from test_nodes import QOS

from tactile_servo.core.robot import ARM_JOINT_NAMES, PAD_JOINT_NAMES, arm_urdf_path, pad_urdf_path
from tactile_servo.core.robot_frames import RobotFrames
from tactile_servo.ros.codecs import (image_32fc1, pressure_cloud, tf_definition, tf_message_cdr,
                                      to_time)
from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, wait_until


def _compose(transforms, leaf):
    """The leaf link's pose in the root's frame, by chaining the parent-to-child transforms."""
    import pinocchio as pin

    by_child = {t.child: t for t in transforms}
    pose = pin.SE3.Identity()
    link = leaf
    while link in by_child:
        t = by_child[link]
        x, y, z, w = t.quaternion_xyzw
        pose = pin.SE3(pin.Quaternion(w, x, y, z).toRotationMatrix(), t.translation) * pose
        link = t.parent
    return pose


@pytest.mark.parametrize("urdf,names", [(arm_urdf_path, ARM_JOINT_NAMES),
                                        (pad_urdf_path, PAD_JOINT_NAMES)])
def test_the_tf_tree_chains_to_the_link_poses_pybullet_computes(urdf, names):
    """The /tf transforms chained from the root give each link's pose as PyBullet (an
    independent implementation of the URDF's kinematics) puts it, at a random joint state."""
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    frames = RobotFrames(urdf())
    rng = np.random.default_rng(4)
    q = rng.uniform(-0.3, 0.3, len(names)) * (0.1 if urdf is pad_urdf_path else 1.0)
    transforms = frames.transforms(list(names), q.tolist())
    sim = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        robot = sim.loadURDF(str(urdf()), useFixedBase=True)
        index = {}
        for j in range(sim.getNumJoints(robot)):
            info = sim.getJointInfo(robot, j)
            index[info[12].decode()] = j
            if info[1].decode() in names:
                sim.resetJointState(robot, j, float(q[list(names).index(info[1].decode())]))
        checked = 0
        for link, j in index.items():
            # URDF link frame = PyBullet's link frame (linkWorldPosition, not the inertial one);
            # PyBullet reports link states in single precision (1.1 m comes back 1.10000002)
            state = sim.getLinkState(robot, j, computeForwardKinematics=True)
            pose = _compose(transforms, link)
            assert np.allclose(pose.translation, state[4], atol=1e-6), link
            x, y, z, w = state[5]
            R = np.array(sim.getMatrixFromQuaternion([x, y, z, w])).reshape(3, 3)
            assert np.allclose(pose.rotation, R, atol=1e-6), link
            checked += 1
        assert checked == len(frames.edges)
    finally:
        sim.disconnect()


def test_the_tf_message_bytes_decode_with_rosbags_and_the_mcap_ros2_decoder():
    """tf2_msgs/TFMessage written without tf2_msgs: two independent decoders read it back."""
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.typesys import Stores, get_typestore

    frames = RobotFrames(arm_urdf_path())
    transforms = frames.transforms(list(ARM_JOINT_NAMES), [0.1] * 7)
    data = tf_message_cdr(12.5, transforms)
    msg = get_typestore(Stores.ROS2_JAZZY).deserialize_cdr(data, "tf2_msgs/msg/TFMessage")
    assert [(t.header.frame_id, t.child_frame_id) for t in msg.transforms] == frames.edges
    assert msg.transforms[0].header.stamp.sec == 12
    assert msg.transforms[0].header.stamp.nanosec == 500_000_000
    assert msg.transforms[3].transform.rotation.w == pytest.approx(
        transforms[3].quaternion_xyzw[3], abs=0.0)

    class Schema:
        id, name, encoding, data = 1, "tf2_msgs/msg/TFMessage", "ros2msg", \
            tf_definition().encode()

    decode = DecoderFactory().decoder_for("cdr", Schema())
    decoded = decode(data)
    assert decoded.transforms[5].child_frame_id == "forearm_skin"
    assert decoded.transforms[5].transform.translation.z == pytest.approx(0.025, abs=1e-12)


def test_the_pressure_cloud_puts_each_tactel_at_its_position_with_its_value():
    positions = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.02, 0.005, 0.0]])
    cloud = pressure_cloud(positions, np.array([0.0, 0.25, 1.0]), 0.5, "forearm_skin",
                           to_time(1.0))
    table = np.frombuffer(bytes(cloud.data), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
                                                    ("p", "<f4"), ("rgb", "<u4")])
    assert np.allclose(table["x"], positions[:, 0]) and np.allclose(table["p"], [0, 0.25, 1])
    from matplotlib import colormaps

    ends = np.round(255 * colormaps["inferno"]([0.0, 0.5, 1.0])[:, :3]).astype(np.uint32)
    expected = (ends[:, 0] << 16) | (ends[:, 1] << 8) | ends[:, 2]
    assert table["rgb"].tolist() == expected.tolist()  # beyond full scale: the map's end


def _server_port(proc, timeout_s=30.0) -> int:
    found = []

    def ready():
        match = re.search(r"ws://127\.0\.0\.1:(\d+)", proc.output())
        if match:
            found.append(int(match.group(1)))
        return bool(found) or proc.poll() is not None

    assert wait_until(ready, timeout_s) and found, proc.output()
    return found[0]


def test_a_websocket_client_subscribes_to_the_skin_frame_and_decodes_it(tmp_path):
    """A client of the Foxglove WebSocket protocol (``websockets``; the SDK's server speaks it
    as subprotocol foxglove.sdk.v1 and refuses the legacy name foxglove.websocket.v1 alone)
    sees skin/frame advertised with its ros2msg schema, subscribes and decodes a frame's CDR
    to the image published; /tf comes from the joint states."""
    from rosbags.typesys import Stores, get_typestore
    from websockets.sync.client import connect

    from tactile_servo.ros.bag import message_definition

    img = image_32fc1(np.arange(45 * 16, dtype=np.float32).reshape(45, 16) * 1e-3)
    img.header.stamp = to_time(2.5)
    joints = JointState(name=list(ARM_JOINT_NAMES), position=[0.1] * 7)
    joints.header.stamp = to_time(2.5)
    with SkinListener() as listener, NodeProcess(
            "tactile_foxglove_bridge", overrides={
                "port": 0, "discovery_period_s": 0.05,
                "topic_whitelist": ["/skin/.*", "/joint_states"]},  # the official's meaning
            log_path=tmp_path / "bridge.log") as bridge:
        frame_pub = listener.node.create_publisher(Image, "skin/frame", QOS)
        joint_pub = listener.node.create_publisher(JointState, "joint_states", QOS)
        hidden_pub = listener.node.create_publisher(Image, "not/whitelisted", QOS)
        hidden_pub.publish(img)
        port = _server_port(bridge)
        assert wait_until(lambda: listener.spin_once(0.01) or (
            frame_pub.get_subscription_count() > 0 and joint_pub.get_subscription_count() > 0),
            30.0, poll_s=0.0), bridge.output()
        with connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"],
                     open_timeout=10) as ws:
            channels, subscribed, got = {}, {}, {}
            deadline = time.monotonic() + 30.0
            while len(got) < 3 and time.monotonic() < deadline:
                frame_pub.publish(img)
                joint_pub.publish(joints)
                try:
                    message = ws.recv(timeout=0.1)
                except TimeoutError:
                    continue
                if isinstance(message, str):
                    doc = json.loads(message)
                    if doc["op"] == "advertise":
                        for ch in doc["channels"]:
                            channels[ch["topic"]] = ch
                            if ch["topic"] in ("/skin/frame", "/tf", "/tf_static"):
                                sub_id = len(subscribed) + 1
                                subscribed[sub_id] = ch["topic"]
                                ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                                    {"id": sub_id, "channelId": ch["id"]}]}))
                    continue
                opcode, sub_id, _log_time = struct.unpack_from("<BIQ", message)
                if opcode == 1 and sub_id in subscribed:
                    got.setdefault(subscribed[sub_id], message[13:])
    assert "/not/whitelisted" not in channels and "/joint_states" in channels
    frame = channels["/skin/frame"]
    assert frame["encoding"] == "cdr" and frame["schemaEncoding"] == "ros2msg"
    assert frame["schemaName"] == "sensor_msgs/msg/Image"
    assert frame["schema"] == message_definition("sensor_msgs/msg/Image")
    received = deserialize_message(got["/skin/frame"], Image)
    assert received == img
    tf = get_typestore(Stores.ROS2_JAZZY).deserialize_cdr(got["/tf"], "tf2_msgs/msg/TFMessage")
    assert tf.transforms[0].child_frame_id == "shoulder_pitch_link"
    static = get_typestore(Stores.ROS2_JAZZY).deserialize_cdr(got["/tf_static"],
                                                              "tf2_msgs/msg/TFMessage")
    assert [t.child_frame_id for t in static.transforms] == ["forearm_skin"]  # the fixed joint
    assert "ws://127.0.0.1:" in bridge.output()  # localhost by default


def test_the_scene_publisher_draws_the_robot_the_pressure_and_the_bottle(tmp_path):
    """/robot_description latched, the pressure cloud at the layout's positions with the
    frame's values, the bottle touching the skin where the ground truth says."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import PointCloud2
    from std_msgs.msg import String
    from test_nodes import LATCHED, line_frame, publish_layout
    from visualization_msgs.msg import MarkerArray

    got = {"description": [], "cloud": [], "markers": []}
    with SkinListener() as listener:
        node = listener.node
        node.create_subscription(String, "/robot_description", got["description"].append,
                                 LATCHED)
        node.create_subscription(PointCloud2, "scene/pressure_cloud", got["cloud"].append, QOS)
        node.create_subscription(MarkerArray, "scene/markers", got["markers"].append, QOS)
        frames = node.create_publisher(Image, "skin/frame", QOS)
        truth_pub = node.create_publisher(Odometry, "sim/contact_truth", QOS)
        publish_layout(listener)
        with NodeProcess("scene_publisher", overrides={"cloud_every": 1},
                         log_path=tmp_path / "scene.log") as proc:
            assert wait_until(lambda: listener.spin_once(0.01) or (
                frames.get_subscription_count() > 0 and truth_pub.get_subscription_count() > 0
                and node.count_publishers("/scene/pressure_cloud") > 0), 30.0, poll_s=0.0)
            truth = Odometry()
            truth.header.frame_id = "forearm_skin"
            truth.pose.pose.position.x, truth.pose.pose.position.z = 0.12, 0.001
            frame = line_frame(1.0, row=20, value=0.3)

            def all_in():
                frames.publish(frame)
                truth_pub.publish(truth)
                listener.spin_once(0.05)
                return all(got.values())

            assert wait_until(all_in, 30.0, poll_s=0.0), (proc.output(), got)
    assert "<robot name=\"trx_arm\">" in got["description"][0].data
    cloud = got["cloud"][-1]
    table = np.frombuffer(bytes(cloud.data), dtype=np.float32).reshape(cloud.width, 5)
    assert cloud.header.frame_id == "forearm_skin" and cloud.width == 706
    assert np.isclose(table[:, 3].max(), 0.3) and (table[:, 3] > 0).sum() >= 3 * 14 - 3
    bottle = got["markers"][-1].markers[0]
    assert bottle.header.frame_id == "forearm_skin"
    assert bottle.pose.position.x == 0.12 and bottle.pose.position.z == pytest.approx(
        0.035 + 0.001)


def test_add_tf_writes_a_bag_foxglove_and_rosbags_read_with_tf(tmp_path):
    """A bag with joint states gets /tf from them; rosbags and the mcap_ros2 decoder read the
    new bag, every message kept."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from tactile_servo.ros.bag import BagWriter, qos_profile
    from tactile_servo.tools.add_tf import add_tf

    # the joint states serialised by rosbags (rclpy's serialize_message leaves trailing bytes
    # that rosbags refuses; what a recorder gets through the middleware has none)
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    w = BagWriter(tmp_path / "bag")
    w.add_topic("/joint_states", "sensor_msgs/msg/JointState", [qos_profile()])
    for k in range(3):
        header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
            sec=0, nanosec=4_000_000 * (k + 1)), frame_id="")
        js = T["sensor_msgs/msg/JointState"](header=header, name=list(ARM_JOINT_NAMES),
                                             position=np.full(7, 0.05 * k),
                                             velocity=np.zeros(0), effort=np.zeros(0))
        w.write("/joint_states", bytes(store.serialize_cdr(js, js.__msgtype__)),
                4_000_000 * (k + 1))
    w.close()
    assert add_tf(tmp_path / "bag", tmp_path / "with_tf", arm_urdf_path()) == 3
    frames = RobotFrames(arm_urdf_path())
    expected = frames.moving_transforms(list(ARM_JOINT_NAMES), [0.1] * 7)
    with AnyReader([tmp_path / "with_tf"]) as reader:
        counts, tf, static = {}, [], []
        for con, _, raw in reader.messages():
            counts[con.topic] = counts.get(con.topic, 0) + 1
            msg = reader.deserialize(raw, con.msgtype)
            if con.topic == "/tf":
                tf.append(msg)
            elif con.topic == "/tf_static":
                static.append((msg, con.ext.offered_qos_profiles))
        assert counts == {"/joint_states": 3, "/tf": 3, "/tf_static": 1}
    # the fixed joints once, latched; the moving ones at every joint state
    assert [t.child_frame_id for t in static[0][0].transforms] == [
        t.child for t in frames.static_transforms()] == ["forearm_skin"]
    assert "transient_local" in str(static[0][1]).lower()
    assert {t.child_frame_id for t in tf[0].transforms}.isdisjoint({"forearm_skin"})
    assert tf[-1].transforms[4].transform.rotation.x == pytest.approx(
        expected[4].quaternion_xyzw[0], abs=1e-15)  # at the last joint state, q = 0.1
    with open(tmp_path / "with_tf" / "bag_0.mcap", "rb") as f:
        decoded = [d for _, c, _, d in make_reader(
            f, decoder_factories=[DecoderFactory()]).iter_decoded_messages() if c.topic == "/tf"]
    assert len(decoded) == 3 and decoded[0].transforms[0].header.frame_id == "base_link"
