"""The nodes' entry-point idiom: exit codes say what went wrong."""
import pytest
from rclpy.node import Node

from tactile_servo.core.config import ConfigError
from tactile_servo.ros.node_main import spin_node


def test_invalid_configuration_at_start_up_exits_2_naming_it(capfd):
    def factory():
        raise ConfigError("pid.kp", -1.0, "[0, 1000] rad/m")

    assert spin_node(factory, "probe", []) == 2
    assert "invalid parameter: parameter 'pid.kp'" in capfd.readouterr().err


def test_a_value_error_while_spinning_is_a_bug_not_an_invalid_parameter(capfd):
    def loop(node, executor):
        raise ValueError("a bug in a callback")

    with pytest.raises(ValueError, match="a bug in a callback"):
        spin_node(lambda: Node("probe"), "probe", [], loop=loop)
    assert "invalid parameter" not in capfd.readouterr().err


def test_a_config_error_while_spinning_is_still_a_parameter(capfd):
    def loop(node, executor):
        raise ConfigError("clock.start_when_subscribed", ["x"], "topics this node publishes")

    assert spin_node(lambda: Node("probe"), "probe", [], loop=loop) == 2
    assert "clock.start_when_subscribed" in capfd.readouterr().err
