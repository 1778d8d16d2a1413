"""The lockstep command delay (sim_bridge.command_delay) and its effect through the world."""
import numpy as np
import pytest

from sim_bridge.command_delay import CommandDelayConfig, DelayedCommands
from tactile_servo.core.config import ConfigError


def test_a_command_acts_from_the_first_step_at_or_after_its_stamp_plus_the_delay():
    d = DelayedCommands(CommandDelayConfig(delay_s=0.004, delay_p99_s=0.0), seed=1)  # fixed
    assert d.push(1.0, np.array([1.0])) == pytest.approx(1.004)
    d.push(1.001, np.array([2.0]))
    assert d.due(1.0035) == []
    assert [q[0] for q in d.due(1.004)] == [1.0]
    assert [q[0] for q in d.due(1.006)] == [2.0]


def test_drawn_delays_have_the_median_and_99th_percentile_asked_and_stay_in_order():
    d = DelayedCommands(CommandDelayConfig(delay_s=0.003, delay_p99_s=0.012), seed=2)
    delays = np.array([d.delay() for _ in range(20000)])
    assert np.median(delays) == pytest.approx(0.003, rel=0.03)
    assert np.percentile(delays, 99) == pytest.approx(0.012, rel=0.08)
    again = DelayedCommands(CommandDelayConfig(delay_s=0.003, delay_p99_s=0.012), seed=2)
    assert again.delay() == delays[0]  # seeded
    dues = [d.push(0.001 * k, np.zeros(1)) for k in range(200)]
    assert np.all(np.diff(dues) >= 0.0)  # a later command never acts before an earlier one


def test_a_p99_below_the_median_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match="delay_p99_s"):
        CommandDelayConfig(delay_s=0.005, delay_p99_s=0.002).check()
