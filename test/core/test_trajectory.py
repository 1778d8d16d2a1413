"""The forearm's reference trajectory (Fig. 9)."""
import numpy as np
import pytest

from tactile_servo.core.bottle.trajectory import ReferenceTrajectoryConfig, reference_offset
from tactile_servo.core.config import ConfigError, from_flat


def test_trajectory_starts_at_rest_peaks_at_half_period_and_returns():
    cfg = ReferenceTrajectoryConfig(amplitude_m=[0.05, 0.0, 0.03], period_s=2.5, start_s=2.0)
    assert np.array_equal(reference_offset(cfg, 1.9), np.zeros(3))
    assert reference_offset(cfg, 2.0 + 1.25) == pytest.approx([0.05, 0.0, 0.03])
    assert reference_offset(cfg, 2.0 + 2.5) == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    dt = 1e-4  # zero velocity at the start: no step in the commanded motion
    v0 = (reference_offset(cfg, 2.0 + dt) - reference_offset(cfg, 2.0)) / dt
    assert np.abs(v0).max() < 1e-3
    assert cfg.active and not ReferenceTrajectoryConfig().active


def test_trajectory_amplitude_needs_three_values():
    with pytest.raises(ConfigError, match="amplitude_m"):
        from_flat(ReferenceTrajectoryConfig, {"amplitude_m": [0.1, 0.0]})
