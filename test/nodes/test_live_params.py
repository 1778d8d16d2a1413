"""Live tuning with set_parameters and QoS overrides on subscriptions, on node processes."""
import pytest
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, JointState
from test_nodes import Harness, features, line_frame, publish_layout

from tactile_servo.core.bottle.features import TactileFeatures
from tactile_servo.core.bottle.pid import PidConfig
from tactile_servo.core.bottle.servo import update_servo
from tactile_servo.core.config import ConfigError, check_live_change, live_names
from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, wait_until
from tactile_servo.spec.bottle_nodes import PidControllerParams, feature_gate, pid_servo


def test_only_gains_references_and_limits_are_live():
    assert live_names(PidControllerParams) == [
        "pid.reference_m", "pid.kp", "pid.ki", "pid.kd", "pid.alpha_limit_rad",
        "pid.alpha_rate_limit_rad_s"]
    check_live_change(PidConfig(), PidConfig(kp=9.0, reference_m=0.12))
    with pytest.raises(ConfigError, match="alpha_rest_rad.*structural"):
        check_live_change(PidConfig(), PidConfig(alpha_rest_rad=0.1))


def _set(listener, client, *params):
    future = client.set_parameters(list(params))
    assert wait_until(lambda: listener.spin_once(0.01) or future.done(), 10.0, poll_s=0.0)
    return future.result().results


def test_a_gain_set_while_running_acts_at_the_next_control_instant_and_a_bad_one_is_refused(
        tmp_path):
    """The node's commands equal the core servo's when that is retuned at the same sample: the
    new gain applies from the next feature message on; values out of range, of the wrong type,
    structural or failing the config's checks are refused with the reason and change nothing."""
    samples = [(0.004 * k, 0.13 + 0.002 * k, 0.01) for k in range(1, 9)]
    with SkinListener() as listener:
        h = Harness(listener, "tactile/features", Odometry, "controller/forearm_tilt", JointState)
        with NodeProcess("pid_controller", log_path=tmp_path / "p.log") as proc:
            h.wait_connected("pid_controller")
            client = AsyncParameterClient(listener.node, "pid_controller")
            assert wait_until(lambda: listener.spin_once(0.01) or client.services_are_ready(),
                              10.0, poll_s=0.0)
            got = [h.send(features(*s)).position[0] for s in samples[:4]]
            (ok,) = _set(listener, client, Parameter("pid.kp", value=12.0))
            assert ok.successful, ok.reason
            got += [h.send(features(*s)).position[0] for s in samples[4:6]]
            refused = [
                _set(listener, client, Parameter("pid.kd", value=-1.0))[0],  # below its range
                _set(listener, client, Parameter("pid.kd", value="fast"))[0],  # wrong type
                _set(listener, client, Parameter("servo.sample_every", value=2))[0],  # read-only
            ]
            got += [h.send(features(*s)).position[0] for s in samples[6:]]
            proc.stop()
    assert not any(r.successful for r in refused), refused
    assert all(r.reason for r in refused), refused
    assert "read-only" in refused[2].reason, refused[2].reason
    # the core servo, retuned after the same sample
    params = PidControllerParams()
    gate, servo = feature_gate(params), pid_servo(params)
    expected = []
    for i, (t, c, v) in enumerate(samples):
        if i == 4:
            servo.retune(PidConfig(**{**params.pid.__dict__, "kp": 12.0}))
        expected.append(update_servo(servo, gate.admit(TactileFeatures(t, True, c, 0.0, v))).alpha)
    assert got == expected
    untouched = pid_servo(params)
    gate = feature_gate(params)
    plain = [update_servo(untouched, gate.admit(TactileFeatures(t, True, c, 0.0, v))).alpha
             for t, c, v in samples]
    assert got[:4] == plain[:4] and got[4] != plain[4]  # the change acted at sample 5


def test_the_features_take_a_best_effort_skin_driver_with_a_qos_override(tmp_path):
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    with SkinListener() as listener:
        h = Harness(listener, "skin/frame", Image, "tactile/features", Odometry)
        h.pub = listener.node.create_publisher(Image, "skin/frame", best_effort)
        publish_layout(listener)
        with NodeProcess("tactile_features", overrides={
                "qos_overrides./skin/frame.subscription.reliability": "best_effort"},
                log_path=tmp_path / "f.log"):
            h.wait_connected("tactile_features")
            assert h.send(line_frame(0.01)).header.stamp.nanosec > 0


@pytest.mark.parametrize("name,value,says", [
    ("qos_overrides./skin/frame.subscription.reliability", "sometimes", "qos_overrides"),
    ("qos_overrides./skin/fram.subscription.reliability", "best_effort", "unknown parameter"),
])
def test_a_bad_qos_override_is_refused_naming_it(tmp_path, name, value, says):
    proc = NodeProcess("tactile_features", overrides={name: value}, log_path=tmp_path / "f.log")
    assert proc.wait(timeout=30) == 2
    assert says in proc.output() and "skin/fra" in proc.output(), proc.output()


def test_a_shared_section_key_a_node_does_not_declare_is_ignored_with_a_warning(tmp_path):
    """``/**`` reaches every node: a key this node does not declare (``robot_name``) is left to
    the nodes that do, with a warning, and the keys it declares apply (``use_sim_time``, the
    PID's gain); the same unknown key in the node's own section is refused, naming it."""
    import yaml
    from rclpy.parameter_client import AsyncParameterClient

    shared = tmp_path / "shared.yaml"
    shared.write_text(yaml.safe_dump({
        "/**": {"ros__parameters": {"use_sim_time": True, "robot_name": "trx",
                                    "pid": {"kp": 7.5}}},
        "pid_controller": {"ros__parameters": {"pid": {"ki": 0.5}}}}))
    with SkinListener() as listener:
        with NodeProcess("pid_controller", [shared], log_path=tmp_path / "p.log") as proc:
            client = AsyncParameterClient(listener.node, "pid_controller")
            assert wait_until(lambda: listener.spin_once(0.01) or client.services_are_ready(),
                              20.0, poll_s=0.0), proc.output()
            future = client.get_parameters(["use_sim_time", "pid.kp", "pid.ki"])
            assert wait_until(lambda: listener.spin_once(0.01) or future.done(), 10.0, poll_s=0.0)
            values = [v.bool_value if i == 0 else v.double_value
                      for i, v in enumerate(future.result().values)]
            assert proc.poll() is None
    assert values == [True, 7.5, 0.5]
    assert "'robot_name' of a '/**' section: not a parameter of this node" in proc.output()
    own = tmp_path / "own.yaml"
    own.write_text(yaml.safe_dump({"pid_controller": {"ros__parameters": {"robot_name": "trx"}}}))
    refused = NodeProcess("pid_controller", [own], log_path=tmp_path / "own.log")
    assert refused.wait(timeout=30) == 2
    assert "'robot_name'" in refused.output() and "unknown parameter" in refused.output()
