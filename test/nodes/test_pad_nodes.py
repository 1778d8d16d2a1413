"""jacobian_servo and pad_ik as processes (paper 001), fed good and bad input by this test."""
import math

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Float64MultiArray
from test_nodes import QOS, Harness

from tactile_servo.core.pad.jacobian_servo import Demonstration
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.codecs import (from_time, image_32fc1, read_jacobian_status, to_time,
                                      twist_message)
from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, wait_until


def pad_image(stamp, values):
    msg = image_32fc1(np.asarray(values, dtype=np.float32))
    msg.header.stamp = to_time(stamp)
    return msg


def twist(msg):
    t = msg.twist
    return np.array([t.linear.y, t.linear.z, t.angular.x, t.linear.x, t.angular.y, t.angular.z])


def test_jacobian_servo_node_follows_stops_on_bad_images_and_reports_every_cycle(tmp_path):
    """Beside the node, its core servo (the node's default parameters), fed every image the
    node decodes, is the reference: each command is the core's; a malformed image stops the
    pad without reaching the servo."""
    from tactile_servo.ros.codecs import image_to_array
    from tactile_servo.spec.pad_nodes import (JacobianServoParams, jacobian_servo,
                                              load_initial_jacobian)

    demo = Demonstration.load(resolve_config_path("demonstrations/object1.npz"))
    core = jacobian_servo(JacobianServoParams())  # the node's: started without a parameter file
    limits = np.array([0.05, 0.01, 0.05])
    with SkinListener() as listener:
        h = Harness(listener, "pad/image", Image, "pad/cmd_twist", TwistStamped)
        statuses = []
        listener.node.create_subscription(Float64MultiArray, "controller/jacobian_status",
                                          statuses.append, QOS)
        with NodeProcess("jacobian_servo", log_path=tmp_path / "j.log") as proc:
            h.wait_connected("jacobian_servo")
            shifted = np.roll(demo.images[0], 1, axis=1)  # the pattern a pitch off
            nan = demo.images[1].copy()
            nan[2, 3] = np.nan
            bad_encoding = pad_image(0.06, demo.images[1])
            bad_encoding.encoding = "mono8"
            pressing = demo.images[1] * 4.0  # about 4 x 7 N: past the 20 N limit
            sent = [pad_image(0.01, demo.images[0]),  # the first step itself: matched
                    pad_image(0.02, shifted),
                    pad_image(0.03, nan),
                    pad_image(0.04, np.zeros((5, 8))),  # no contact
                    pad_image(0.05, np.zeros((4, 8))),  # the wrong size
                    bad_encoding,
                    pad_image(0.07, pressing)]
            outs = [h.send(m) for m in sent]
            assert wait_until(lambda: listener.spin_once(0.01) or len(statuses) >= 5, 5.0,
                              poll_s=0.0)
            proc.stop()
    core_out = []
    for m in [sent[i] for i in (0, 1, 2, 3, 6)]:  # the images the node decodes
        core_out.append(core.update(from_time(m.header.stamp), image_to_array(m, demo.shape)))
        if len(core_out) == 2:  # the shifted image: the step the servo was driving to
            error = core.sequencer.desired.astype(float).ravel() - shifted.ravel()
    v = np.array([twist(o) for o in outs])
    assert np.all(np.isfinite(v)) and np.all(v[:, 3:] == 0.0)
    assert np.all(np.abs(v[:, :3]) <= limits + 1e-12)
    # every image the servo saw (the two malformed ones never reach it): the core's command
    assert v[[0, 1, 2, 3, 6], :3].tolist() == [o.velocity.tolist() for o in core_out]
    assert [o.status.value for o in core_out[:4]] == ["FOLLOWING", "FOLLOWING", "BAD_INPUT",
                                                      "NO_CONTACT"]
    assert np.any(v[1, :3] != 0.0)  # a shifted image: the servo moves the pad
    # the way that closes the image error: by the pad's shipped Jacobian (measured offline,
    # not the servo's running estimate) the commanded motion moves the image towards the
    # desired step's; a sign error in the law would move it away
    J0 = load_initial_jacobian(JacobianServoParams().jacobian_file).J
    assert float(error @ (J0 @ v[1, :3])) > 0.0
    assert np.all(v[2, :3] == 0.0)  # NaN: stopped
    assert v[3, 0] == 0.0 and v[3, 1] > 0.0  # no contact: backs off (up), holds y and roll
    assert np.all(v[4:6, :3] == 0.0)  # malformed: rejected, stopped
    assert v[6, :3].tolist() == [0.0, 0.005, 0.0]  # the force limit: lifted, y and roll held
    assert [from_time(o.header.stamp) for o in outs] == pytest.approx(
        [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07])
    values = [read_jacobian_status(s) for s in statuses]  # numbers, named by the label
    assert [v["status"] for v in values[:4]] == ["FOLLOWING", "FOLLOWING", "BAD_INPUT",
                                                  "NO_CONTACT"]
    assert values[0]["step"] == 1 and values[0]["ncc"] == pytest.approx(1.0)
    assert values[0]["steps_total"] == demo.steps
    assert math.isfinite(values[0]["condition"])
    assert [v["t"] for v in values[:4]] == pytest.approx([0.01, 0.02, 0.03, 0.04])
    assert values[4]["status"] == "FORCE_LIMIT" and values[4]["contact_force"] >= 20.0
    assert values[0]["contact_force"] == pytest.approx(
        float(np.clip(demo.images[0], 0, None).sum()) * 1e3 * 25e-6, rel=1e-5)
    out = proc.output()
    for field in ("height", "encoding"):
        assert f"field '{field}'" in out, (field, out)


def test_pad_ik_node_integrates_twists_and_rejects_what_the_robot_cannot_do(tmp_path):
    with SkinListener() as listener:
        h = Harness(listener, "pad/cmd_twist", TwistStamped, "joint_commands", JointState)
        joints = listener.node.create_publisher(JointState, "joint_states", QOS)
        forward = []  # a forward_command_controller's input, in its joint order
        listener.node.create_subscription(Float64MultiArray, "pad_controller/commands",
                                          forward.append, QOS)
        with NodeProcess("pad_ik", overrides={
                "forward_command.topic": "pad_controller/commands",
                "forward_command.joints": ["pad_roll", "pad_y", "pad_z"]},
                log_path=tmp_path / "ik.log") as proc:
            h.wait_connected("pad_ik")
            state = JointState(name=["pad_y", "pad_z", "pad_roll"],
                               position=[0.01, -0.008, 0.0])
            state.header.stamp = to_time(0.0)
            listener.wait_subscribed("pad_ik: state", joints)
            # a twist before the first joint state gets no answer: repeat both until one comes
            # (the joint state is latched by nothing, and delivery order across topics is free)
            while not h.received:
                joints.publish(state)
                h.pub.publish(twist_message(to_time(0.01), (0.01, 0.0, 0.0)))
                wait_until(lambda: listener.spin_once(0.01) or h.received, 1.0, poll_s=0.0)
            first = h.received[0]
            second = h.send(twist_message(to_time(0.02), (0.01, 0.0, 0.0)))
            sideways = twist_message(to_time(0.03), (0.01, 0.0, 0.0))
            sideways.twist.linear.x = 0.01
            repeated = h.send(sideways)
            nan = h.send(twist_message(to_time(0.04), (0.0, math.nan, 0.0)))
            assert wait_until(lambda: listener.spin_once(0.01) or len(forward) >= 4, 5.0,
                              poll_s=0.0)
            proc.stop()
    assert list(first.name) == ["pad_y", "pad_z", "pad_roll"]
    # every joint command, also as the controller takes it: data in its joints' order
    for joint_state, array in zip([first, second, repeated, nan], forward[-4:]):
        y, z, roll = joint_state.position
        assert array.data.tolist() == [roll, y, z] and not array.layout.dim
    assert first.position.tolist() == pytest.approx([0.01, -0.008, 0.0], abs=1e-9)
    assert second.position[0] == pytest.approx(0.01 + 0.01 * 0.01, abs=1e-9)
    assert repeated.position.tolist() == nan.position.tolist() == second.position.tolist()
    out = proc.output()
    for field in ("twist.linear.x", "twist.linear.z"):
        assert f"field '{field}'" in out, (field, out)


def test_pad_ik_node_holds_a_twist_for_its_frames_joint_state_and_bounds_the_target(tmp_path):
    """With max_lead: a twist stamped ahead of the newest joint state waits for the next joint
    state (in lockstep its own frame's), then is answered; its target stays within the lead of
    that measured pose, however long the twist asks to press down."""
    with SkinListener() as listener:
        h = Harness(listener, "pad/cmd_twist", TwistStamped, "joint_commands", JointState)
        joints = listener.node.create_publisher(JointState, "joint_states", QOS)
        with NodeProcess("pad_ik", overrides={"max_lead": [0.002, 0.001, 0.05]},
                         log_path=tmp_path / "ik.log"):
            h.wait_connected("pad_ik")
            listener.wait_subscribed("pad_ik: state", joints)

            def state(stamp):
                msg = JointState(name=["pad_y", "pad_z", "pad_roll"],
                                 position=[0.0, -0.008, 0.0])
                msg.header.stamp = to_time(stamp)
                return msg

            while not h.received:  # the first joint state anchors, the first twist answers
                joints.publish(state(0.0))
                h.pub.publish(twist_message(to_time(0.0), (0.0, 0.0, 0.0)))
                wait_until(lambda: listener.spin_once(0.01) or h.received, 1.0, poll_s=0.0)
            count = len(h.received)
            for k in range(1, 30):  # pressing down at 10 mm/s, the stage never moving
                h.pub.publish(twist_message(to_time(0.01 * k), (0.0, -0.01, 0.0)))
                held = not wait_until(lambda: listener.spin_once(0.01) or
                                      len(h.received) > count, 0.3, poll_s=0.0)
                joints.publish(state(0.01 * k))  # the frame's joint state, after its twist
                assert wait_until(lambda: listener.spin_once(0.01) or len(h.received) > count,
                                  5.0, poll_s=0.0)
                count = len(h.received)
                assert held, k  # no answer before its frame's joint state
    z = [m.position[1] for m in h.received]
    assert min(z) >= -0.008 - 0.001 - 1e-9  # never more than 1 mm below the measured stage
    assert min(z) < -0.0085  # but it did press: the bound, not a stop


def test_a_forward_command_order_with_a_joint_the_robot_lacks_is_refused(tmp_path):
    proc = NodeProcess("pad_ik", overrides={"forward_command.topic": "c",
                                            "forward_command.joints": ["pad_y", "elbow"]},
                       log_path=tmp_path / "ik.log")
    assert proc.wait(timeout=30) == 2
    assert "forward_command.joints" in proc.output() and "pad_roll" in proc.output()


@pytest.mark.parametrize("node,topic", [("pad_sim", "pad/image"), ("jacobian_servo", "pad/cmd_twist"),
                                        ("pad_teacher", "pad/cmd_twist"),
                                        ("pad_ik", "joint_commands")])
def test_each_pad_node_starts_from_its_shipped_parameter_file(tmp_path, node, topic):
    """rclpy reads config/<node>.yaml (``--params-file``); the node comes up, advertises its
    output and stops cleanly on SIGINT."""
    with SkinListener() as listener:
        with NodeProcess(node, [resolve_config_path(f"{node}.yaml")],
                         log_path=tmp_path / f"{node}.log") as proc:
            assert wait_until(lambda: listener.spin_once(0.01) or
                              listener.node.count_publishers("/" + topic) > 0, 30.0,
                              poll_s=0.0), proc.output()
            code = proc.stop()
    assert code == 0, proc.output()
