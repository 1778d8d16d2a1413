"""The nodes' entry-point idiom: exit codes say what went wrong."""
import time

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


def test_the_drain_on_stop_serves_until_the_node_handled_nothing_new_for_its_quiet_time(
        monkeypatch):
    from tactile_servo.ros import node_main

    class Recorder:  # the backlog arrives one message per spin, 40 in all
        handled = 0

        def messages_handled(self):
            return self.handled

    class Executor:
        spins = 0

        def spin_once(self, timeout_sec):
            self.spins += 1
            if recorder.handled < 40:
                recorder.handled += 1
            else:
                time.sleep(timeout_sec)

    recorder, executor = Recorder(), Executor()
    monkeypatch.setattr(node_main.rclpy, "ok", lambda: True)
    clock = iter(range(10**6))  # each look at the clock: a quarter of a second later
    monkeypatch.setattr(node_main.time, "monotonic", lambda: 0.25 * next(clock))
    node_main.drain(executor, [recorder], quiet_s=3.0)
    assert recorder.handled == 40  # the whole backlog, though it took far longer than 3 s
    assert 40 + 3.0 / 0.25 / 2 <= executor.spins <= 40 + 3.0 / 0.25  # then the quiet time
    # a backlog without end: the drain gives up at its limit
    recorder.handled, executor.spins = -10**6, 0
    node_main.drain(executor, [recorder], quiet_s=3.0)
    assert executor.spins <= node_main.DRAIN_LIMIT_S / 0.25
