"""The skin is as noisy as paper 000 says (section II-C, Fig. 4), on a rolling bottle."""
import pytest

from tactile_servo.bench.calibration_map import FIR_NOISE_MIN
from tactile_servo.bench.skin_noise import configs, rolling_velocity_noise


@pytest.fixture(scope="module")
def default_skin():
    return rolling_velocity_noise(*configs())


def test_the_velocity_is_not_usable_even_after_the_fir(default_skin):
    """The noise that passes the features' FIR-31 (10 Hz) has at least 0.3 of the RMS of the
    true velocity (claim 1 of docs/calibration.md), and the raw differences' error is larger
    than the signal."""
    vn = default_skin
    assert vn.samples > 1500  # in contact the whole time
    assert vn.fir_ratio >= FIR_NOISE_MIN, vn
    assert vn.raw_ratio > 1.0, vn


def test_the_skin_before_the_read_out_effects_was_far_less_noisy():
    """The check above can fail: with the matrix, controller and creep effects off the FIR's
    output is usable (white per-tactel noise, drift and gain mismatch only: about 0.06)."""
    from tactile_servo.bench.skin_noise import effects_off_sets

    vn = rolling_velocity_noise(*configs(effects_off_sets()))
    assert vn.fir_ratio < 0.15 and vn.raw_ratio < 1.0, vn
