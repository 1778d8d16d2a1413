"""The services a user calls on running nodes (std_srvs, through a real rclpy client): pause,
resume and reset a servo, reset a simulated world while the run goes on."""
import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from test_nodes import Harness, features

from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, wait_until

pytestmark = pytest.mark.nodes


def call(listener, srv_type, name, request):
    client = listener.node.create_client(srv_type, name)
    assert wait_until(lambda: listener.spin_once(0.01) or client.service_is_ready(), 20.0,
                      poll_s=0.0), f"no service {name}"
    future = client.call_async(request)
    assert wait_until(lambda: listener.spin_once(0.01) or future.done(), 10.0, poll_s=0.0)
    return future.result()


def test_a_paused_pid_holds_its_command_resumes_from_it_and_a_reset_brings_it_to_rest(
        tmp_path):
    """Beside the node, its core (the same parameters, fed the same records and the same
    pause/reset calls) is the reference: the node answers every record as it does. Resumed,
    the first command is one rate-limited step from the held one; after a reset, a record at
    the reference is answered with the configured rest tilt."""
    from tactile_servo.core.bottle.servo import FIRST_SAMPLE_PERIOD_S
    from tactile_servo.ros.codecs import read_features_message
    from tactile_servo.spec.bottle_nodes import PidControllerParams, pid_servo, tilt_controller

    params = PidControllerParams()  # the node's: started without a parameter file
    core = tilt_controller(params, pid_servo(params))
    pairs = []  # (the node's reply, the core's answer) per record

    def send(msg):
        reply = h.send(msg)
        pairs.append((reply, core.answer(read_features_message(msg))))
        return reply

    with SkinListener() as listener:
        h = Harness(listener, "tactile/features", Odometry, "controller/forearm_tilt", JointState)
        with NodeProcess("pid_controller", log_path=tmp_path / "p.log"):
            h.wait_connected("pid_controller")
            moving = [send(features(0.004 * k, 0.13 + 0.01 * k, 0.0)).position[0]
                      for k in range(1, 4)]
            paused = call(listener, SetBool, "/pid_controller/pause", SetBool.Request(data=True))
            assert paused.message == core.pause(True)
            # the state on /diagnostics says so (published at once on the change)
            assert wait_until(lambda: listener.spin_once(0.01) or listener.statuses.get(
                "pid_controller: state", {}).get("paused") == "true", 10.0, poll_s=0.0)
            held = [send(features(0.004 * k, 0.10, 0.0)) for k in range(4, 7)]
            again = call(listener, SetBool, "/pid_controller/pause", SetBool.Request(data=True))
            assert again.message == core.pause(True)
            resumed = call(listener, SetBool, "/pid_controller/pause",
                           SetBool.Request(data=False))
            assert resumed.message == core.pause(False)
            after = [send(features(0.028 + 0.004 * k, 0.16 + 0.01 * k, 0.0)).position[0]
                     for k in range(2)]
            reset = call(listener, Trigger, "/pid_controller/reset", Trigger.Request())
            assert reset.message == core.reset()
            rest = send(features(0.04, 0.13, 0.0)).position[0]
    # every command (and its rate) is the core's, to the bit
    assert [(m.position[0], m.velocity[0]) for m, _ in pairs] == [
        (a.alpha, a.rate_rad_s) for _, a in pairs]
    assert moving[0] != moving[-1]  # servoing: the command changes
    # paused: every feature answered (the lockstep simulator waits for it) with the held command
    assert [m.position[0] for m in held] == [moving[-1]] * 3
    assert [m.velocity[0] for m in held] == [0.0] * 3
    assert paused.success and "paused" in paused.message
    assert again.success and again.message == "already paused"
    assert resumed.success and "resumed" in resumed.message
    # resumed as after a gap: the first-sample rule from the held command. Its P term
    # (3 rad/m * 30 mm) asks far more than the rate limit allows in one sample, so the command
    # moves exactly one step r T up from the held one (from rest, or unlimited, it would not)
    step = params.pid.alpha_rate_limit_rad_s * FIRST_SAMPLE_PERIOD_S
    assert after[0] == pytest.approx(moving[-1] + step, abs=1e-12)
    assert abs(after[0] - moving[-1]) <= step + 1e-12
    assert after[1] != after[0]  # and servoing on
    assert reset.success and "reset" in reset.message
    # from rest, a record at the reference asks for no change: the command is the rest tilt
    assert rest == params.pid.alpha_rest_rad
    assert abs(after[-1] - rest) > step  # not reachable from the last command in one step


def test_a_simulator_reset_puts_the_world_back_while_sim_time_goes_on(tmp_path):
    """The bottle world in real time with a push at 0.3 s: after ``/bottle_sim/reset`` the
    bottle is back at its start and the arm at its initial joints, and sim time keeps counting
    (the truth and joint states say so; the loop status counts the reset)."""
    with SkinListener() as listener:
        with NodeProcess("bottle_sim", overrides={
                "clock.mode": "realtime", "clock.duration_s": 0.0,
                "sim.world.disturbance.times_s": [0.3],
                "sim.world.disturbance.impulses_n_s": [0.05]},
                log_path=tmp_path / "s.log") as proc:
            assert wait_until(lambda: listener.spin_once(0.01) or (
                listener.truth and listener.truth[-1][0] > 1.0), 60.0, poll_s=0.0), proc.output()
            before = listener.truth[-1]
            answer = call(listener, Trigger, "/bottle_sim/reset", Trigger.Request())
            asked_at = listener.truth[-1][0]
            assert wait_until(lambda: listener.spin_once(0.01) or listener.statuses.get(
                "bottle_sim: loop", {}).get("resets") == "1", 10.0, poll_s=0.0)
            n = len(listener.truth)
            assert wait_until(lambda: listener.spin_once(0.01) or len(listener.truth) > n + 2,
                              10.0, poll_s=0.0)
            after = listener.truth[n + 1]
            joints = listener.joints[-1][1]
    assert answer.success and "back to its start" in answer.message
    assert abs(before[1] - 0.13) > 0.005  # pushed away from its start (c = 0.13 m)
    assert after[0] > asked_at  # sim time went on
    assert abs(after[1] - 0.13) < 0.002  # back at its start
    assert joints[3] == pytest.approx(0.7, abs=0.02)  # the elbow at its initial position


def test_the_jacobian_servo_pauses_halts_on_a_timed_out_step_and_is_re_armed(tmp_path):
    """Paused, the pad is stopped; a step not matched within its time-out halts the servo (zero
    velocity for every image after) until ``/jacobian_servo/rearm``; re-arming a servo that has
    not halted is refused with the reason."""
    import numpy as np
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import Image
    from test_pad_nodes import pad_image, twist

    from tactile_servo.core.pad.jacobian_servo import Demonstration
    from tactile_servo.paths import resolve_config_path

    demo = Demonstration.load(resolve_config_path("demonstrations/object1.npz"))
    far = demo.images[-1]  # no match for step 1
    with SkinListener() as listener:
        h = Harness(listener, "pad/image", Image, "pad/cmd_twist", TwistStamped)
        with NodeProcess("jacobian_servo", overrides={"servo.sequencer.step_timeout_s": 0.05},
                         log_path=tmp_path / "j.log"):
            h.wait_connected("jacobian_servo")
            refused = call(listener, Trigger, "/jacobian_servo/rearm", Trigger.Request())
            moving = twist(h.send(pad_image(0.01, demo.images[0])))  # step 0 matched
            call(listener, SetBool, "/jacobian_servo/pause", SetBool.Request(data=True))
            paused = twist(h.send(pad_image(0.02, demo.images[1])))
            call(listener, SetBool, "/jacobian_servo/pause", SetBool.Request(data=False))
            halted = [twist(h.send(pad_image(0.03 + 0.02 * k, far))) for k in range(6)]
            assert wait_until(lambda: listener.spin_once(0.01) or listener.statuses.get(
                "jacobian_servo: state", {}).get("halted") == "true", 10.0, poll_s=0.0)
            rearmed = call(listener, Trigger, "/jacobian_servo/rearm", Trigger.Request())
            again = twist(h.send(pad_image(0.2, demo.images[1])))
    assert not refused.success and "not halted" in refused.message
    assert np.any(moving[:3] != 0.0) and not np.any(paused)
    assert not np.any(halted[-1])  # halted: stopped
    assert rearmed.success and rearmed.message.startswith("re-armed at step")
    assert np.any(again[:3] != 0.0)  # servoing again
