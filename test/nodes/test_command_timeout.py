"""The simulator's lockstep handshake when the answer does not come (sim_bridge/sim_node.py,
``clock.command_timeout_s``): after each frame it waits for the joint command answering it;
after the timeout it counts a command timeout and goes on with the last command it has."""
from types import SimpleNamespace

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.codecs import status_values, to_time
from tactile_servo.ros.qos import reliable
from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, isolate_ros_environment, wait_until

pytestmark = pytest.mark.nodes

ELBOW = 3
FRAME = 1 / 300  # the default scan period


class FakeClock:
    """sim_node's wall clock (time.monotonic and perf_counter), advanced by the executor below
    only: a timeout happens after exactly so many waits, however loaded the machine."""

    def __init__(self):
        self.t = 0.0

    def now(self) -> float:
        return self.t


class Controller:
    """Stands in for the controller chain: answers each of the first ``answers`` frames the
    simulator publishes with a joint command stamped at the frame (through the real
    subscription, waited for in wall time, so it always arrives at once in fake time), elbow
    0.70 + 0.004 k; then falls silent."""

    def __init__(self, node, helper, answers):
        self.node, self.answers = node, answers
        self.pub = helper.create_publisher(JointState, "joint_commands", reliable())
        self.sent: list[float] = []  # elbow of each command sent

    def answer_if_due(self, executor) -> bool:
        """Whether a command was sent (and has arrived)."""
        node = self.node
        waiting = node.last_command_stamp < node.last_frame_stamp - 1e-9
        if not waiting or node.timing.frames > self.answers:
            return False
        stamp = node.last_frame_stamp
        elbow = 0.70 + 0.004 * len(self.sent)
        msg = JointState(name=["elbow"], position=[elbow])
        msg.header.stamp = to_time(stamp)  # whole ns: the handshake allows 1 ns
        self.pub.publish(msg)
        self.sent.append(elbow)
        assert wait_until(lambda: executor.spin_once(timeout_sec=0.01) is None
                          and node.last_command_stamp >= stamp - 1e-9, 20.0, poll_s=0.0), \
            "the command did not reach the simulator"
        return True


class SteppingExecutor:
    """The node's executor as run_sim_node sees it: each spin serves what is ready (no wall
    wait) and moves the fake clock on by the timeout asked for, unless the answer came in it."""

    def __init__(self, real, clock, controller):
        self.real, self.clock, self.controller = real, clock, controller

    def spin_once(self, timeout_sec=None):
        if self.controller.answer_if_due(self.real):
            return
        self.real.spin_once(timeout_sec=0.0)
        self.clock.t += timeout_sec or 0.0


def test_unanswered_frames_time_out_once_each_after_the_timeout_and_the_last_command_holds(
        monkeypatch):
    """bottle_sim in this process (lockstep, handshake on, 2 s timeout, 0.1 s of sim time):
    the first 10 frames are answered at once, the other 20 not. Each of those 20 counts one
    command timeout after 2 s of (fake) wall time, no sooner, and the run goes on to its end
    with the arm driven by the last command received."""
    import sim_bridge.sim_node as sim_node
    from sim_bridge.bottle.node import BottleSimNode

    isolate_ros_environment()
    clock = FakeClock()
    monkeypatch.setattr(sim_node, "time", SimpleNamespace(monotonic=clock.now,
                                                          perf_counter=clock.now))
    context = rclpy.Context()
    rclpy.init(context=context)
    # sim_node asks the default context whether to go on: this test's own context instead
    monkeypatch.setattr(sim_node, "rclpy", SimpleNamespace(ok=context.ok))
    try:
        timeout = 2.0
        node = BottleSimNode(context=context, parameter_overrides=[
            Parameter("clock.wait_for_command", value=True),
            Parameter("clock.command_timeout_s", value=timeout),
            Parameter("clock.duration_s", value=0.0999)])  # 30 frames
        helper = rclpy.create_node("fake_controller", context=context)
        controller = Controller(node, helper, answers=10)
        real = SingleThreadedExecutor(context=context)
        real.add_node(node)
        real.add_node(helper)
        # the start gate waits for a publisher on joint_commands: let discovery show it first
        assert wait_until(lambda: real.spin_once(timeout_sec=0.01) is None
                          and node.count_publishers(node.command_topic) > 0, 20.0, poll_s=0.0)
        published = []  # (fake wall time, frame stamp) at each frame's publication
        frame_of = node.publish_frame

        def publish_frame(result):
            published.append((clock.t, result.frame.stamp_s))
            return frame_of(result)

        monkeypatch.setattr(node, "publish_frame", publish_frame)
        diagnostics = []
        monkeypatch.setattr(node.pub_diagnostics, "publish", diagnostics.append)

        sim_node.run_sim_node(node, SteppingExecutor(real, clock, controller))

        assert len(published) == 30 and node.world.time_s == pytest.approx(0.1)
        assert node.command_timeouts == 20  # one per unanswered frame
        assert len(controller.sent) == 10
        waits = np.diff([t for t, _ in published])
        # answered frames go on at once; an unanswered one waits the timeout (and at most one
        # more 10 ms spin of the handshake's loop) before the next frame
        assert np.all(waits[:10] == 0.0)
        assert np.all(waits[10:] > timeout) and np.all(waits[10:] < timeout + 0.02)
        # the last command received holds: the motors' target, and the elbow goes on towards it
        last = controller.sent[-1]
        assert node.sim.world.q_cmd[ELBOW] == pytest.approx(last)
        assert node.joint_input.positions[ELBOW] == pytest.approx(last)
        elbow = node.sim.world.joint_state()[0][ELBOW]
        assert 0.70 < elbow < last + 1e-3 and last - elbow < 0.5 * (last - 0.70)
        # the final loop status says so too
        final = [status_values(s) for d in diagnostics for s in d.status
                 if s.name == "bottle_sim: loop"][-1]
        assert final["final"] == "true" and final["command_timeouts"] == "20"
        assert int(final["frames"]) == 30
    finally:
        # the nodes go with the test: the simulator's latched /skin/layout would otherwise
        # stay on the domain and reach a later test's recorder
        for n in (locals().get("helper"), locals().get("node")):
            if n is not None:
                n.destroy_node()
        rclpy.try_shutdown(context=context)


def test_the_bottle_sim_process_without_a_controller_times_out_every_frame_and_runs_on(
        tmp_path):
    """The installed node, lockstep with the handshake and nobody answering (a publisher on
    joint_commands, as the start gate wants, that never sends): every one of its 10 frames
    times out once (50 ms each), the run reaches its end, and the arm holds its initial
    command. The count is exact at any machine load: a frame either gets an answer or not."""
    with SkinListener() as listener:
        listener.node.create_publisher(JointState, "joint_commands", reliable())  # silent
        proc = NodeProcess("bottle_sim", [resolve_config_path("bottle_sim.yaml")], {
            "clock.wait_for_command": True, "clock.command_timeout_s": 0.05,
            "clock.duration_s": 0.0333, "clock.start_when_subscribed": ["joint_states"]},
            log_path=tmp_path / "sim.log")

        def all_in():  # the final loop status and every frame's joint states (reliable)
            return (listener.statuses.get("bottle_sim: loop", {}).get("final") == "true"
                    and len(listener.joints) == 10)

        assert wait_until(lambda: listener.spin_once(0.01) or all_in(), 60, poll_s=0.0), \
            proc.output()
        # the final status comes after the loop has ended: stop the node's wait for the
        # middleware's acknowledgements (heartbeat rounds, seconds) rather than sit it out
        assert proc.stop() == 0, proc.output()
    status = listener.statuses["bottle_sim: loop"]
    assert status["command_timeouts"] == "10" and status["frames"] == "10"
    assert "10 command timeouts" in proc.output()
    assert float(status["sim_time_s"]) == pytest.approx(10 * FRAME)  # ran on to its end
    q0 = [-0.7, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0]  # config/bottle_sim.yaml's initial posture
    assert np.allclose(listener.joints[-1][1], q0, atol=2e-3)
