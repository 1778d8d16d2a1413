"""The skin's read-out effects (sim_bridge/bottle/skin.py), each alone on a made-up load: the
creep's lag and hysteresis in the force domain, and the matrix's and controllers' effects on
the counts (``SkinEmulator._matrix_effects``, the stage between the response and the white
noise)."""
import math

import numpy as np
import pytest

from sim_bridge.bottle.skin import ReadoutConfig, SkinConfig, SkinEmulator
from tactile_servo.core.skin_layout import SkinCalibration, SkinLayout
from tactile_servo.paths import resolve_config_path

RATE = 250.0


@pytest.fixture(scope="module")
def calibration():
    layout = SkinLayout.load(resolve_config_path("skin/forearm_layout.yaml"))
    return SkinCalibration.load(resolve_config_path("skin/forearm_calibration.csv"), layout)


def skin_with(calibration, **effects) -> SkinEmulator:
    """A skin with every effect off, no noise, no quantisation, no dead tactels, and
    ``effects`` on."""
    off = SkinConfig().noise_free()
    readout = ReadoutConfig(**{**vars(off.readout), "dead_from_calibration": False, **effects})
    config = SkinConfig(foam=off.foam, scan=off.scan, readout=readout)
    config.scan.frame_rate_hz = RATE
    return SkinEmulator(calibration, config, 1.0 / (4 * RATE), (-1.0, 1.0, -1.0, 1.0), seed=3)


def test_with_every_effect_off_the_reading_is_the_force(calibration):
    skin = skin_with(calibration)
    force = np.linspace(0.0, 2.0, skin.n)
    assert np.allclose(skin.read_out(force), force, rtol=1e-9, atol=1e-12)


def test_creep_lags_a_rising_load_and_releases_it_more_slowly(calibration):
    c, rise, release = 0.3, 0.05, 0.3
    skin = skin_with(calibration, creep_fraction=c, creep_rise_time_s=rise,
                     creep_release_time_s=release)
    f = np.full(skin.n, 1.0)
    readings = [skin.read_out(f)[0] for _ in range(50)]  # 0.2 s loaded
    a_rise = 1.0 - math.exp(-1.0 / (RATE * rise))
    assert readings[0] == pytest.approx((1 - c) + c * a_rise, rel=1e-9)
    assert readings[-1] == pytest.approx((1 - c) + c * (1 - (1 - a_rise) ** 50), rel=1e-9)
    z = 1 - (1 - a_rise) ** 50
    off = [skin.read_out(np.zeros(skin.n))[0] for _ in range(25)]  # unloaded for 0.1 s
    a_release = 1.0 - math.exp(-1.0 / (RATE * release))
    assert off[0] == pytest.approx(c * z * (1 - a_release), rel=1e-9)  # a trail, not 0
    assert off[-1] == pytest.approx(c * z * (1 - a_release) ** 25, rel=1e-9)
    assert a_release < a_rise  # hysteresis: released more slowly than taken up


def test_row_gain_noise_scales_a_whole_row_alike_and_is_correlated_in_time(calibration):
    tau = 0.025
    skin = skin_with(calibration, row_gain_noise=0.25, row_gain_time_constant_s=tau)
    rows = skin._rows
    base = np.full(skin.n, 1000.0)
    ratios = []
    for _ in range(4000):
        counts = base.copy()
        skin._matrix_effects(counts)
        r = counts / base
        for row in (3, 7):
            assert np.ptp(r[rows == row]) < 1e-12  # one factor per row
        ratios.append([r[rows == 3][0], r[rows == 7][0]])
    g = np.array(ratios) - 1.0
    assert g.std(axis=0) == pytest.approx([0.25, 0.25], rel=0.1)
    lag1 = np.corrcoef(g[:-1, 0], g[1:, 0])[0, 1]
    assert lag1 == pytest.approx(math.exp(-1.0 / (RATE * tau)), abs=0.05)
    assert abs(np.corrcoef(g[:, 0], g[:, 1])[0, 1]) < 0.1  # rows independent


def test_scan_crosstalk_leaves_a_share_of_the_previous_row_of_the_same_controller(calibration):
    skin = skin_with(calibration, scan_crosstalk=0.1)
    after = np.flatnonzero(skin._previous >= 0)[20]  # a tactel with one read before it
    before = skin._previous[after]
    counts = np.zeros(skin.n)
    counts[before] = 1000.0
    skin._matrix_effects(counts)
    assert counts[after] == pytest.approx(100.0)
    assert counts[before] == 1000.0 and np.count_nonzero(counts) == 2
    first_rows = np.flatnonzero(skin._previous < 0)  # a controller's first row: nothing before
    counts = np.zeros(skin.n)
    counts[first_rows[0]] = 1000.0
    skin._matrix_effects(counts)
    assert np.count_nonzero(counts) <= 2


def test_ghosting_adds_load_where_loaded_rows_and_columns_cross(calibration):
    skin = skin_with(calibration, ghosting=0.05)
    rows, cols = skin._rows, skin._cols_of
    a = np.flatnonzero((rows == 4))[2]
    b = np.flatnonzero((rows == 9) & (cols != cols[a]))[3]
    ghosts = np.flatnonzero(((rows == rows[a]) & (cols == cols[b]))
                            | ((rows == rows[b]) & (cols == cols[a])))
    counts = np.zeros(skin.n)
    counts[[a, b]] = 1000.0
    skin._matrix_effects(counts)
    assert len(ghosts) == 2 and np.all(counts[ghosts] == pytest.approx(0.05 * 1000 * 1000 / 2000))
    others = np.setdiff1d(np.arange(skin.n), np.concatenate([[a, b], ghosts]))
    assert np.all(counts[others] == 0.0)


def test_each_controller_has_its_own_gain_and_offset(calibration):
    skin = skin_with(calibration, controller_gain_std=0.05, controller_offset_counts=20.0)
    counts = np.full(skin.n, 1000.0)
    skin._matrix_effects(counts)
    blocks = skin._block
    assert len(set(blocks)) == 3  # three read-out controllers
    per_block = [np.unique(np.round(counts[blocks == k], 9)) for k in range(3)]
    assert all(len(v) == 1 for v in per_block)  # one gain and offset per controller
    assert len({float(v[0]) for v in per_block}) == 3


def test_row_and_column_noise_are_shared_along_their_lines(calibration):
    skin = skin_with(calibration, row_noise_counts=10.0)
    counts = np.zeros(skin.n)
    skin._matrix_effects(counts)
    rows = skin._rows
    assert np.ptp(counts[rows == 5]) < 1e-12 and counts[rows == 5][0] != 0.0
    skin = skin_with(calibration, column_noise_counts=10.0)
    counts = np.zeros(skin.n)
    skin._matrix_effects(counts)
    cols = skin._cols_of
    assert np.ptp(counts[cols == 6]) < 1e-12 and counts[cols == 6][0] != 0.0
