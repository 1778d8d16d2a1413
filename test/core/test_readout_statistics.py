"""The skin read-out's statistics against its configuration (sim_bridge/bottle/skin.py,
``SkinEmulator.read_out``): a constant, known load over many frames, each effect alone, seeded.

The readings are forces; the noise is configured in ADC counts, so each reading is mapped back
through the driver's nominal response (what it inverts) to the counts it came from, and the
known noise-free counts are subtracted. Tolerances come from the sample size: a bound that a
correct emulator would break with probability about 1e-6 (whatever the seed), so a failure
means the emulator is off, not unlucky. The matrix and controller effects, the creep and the
response itself are covered in test_readout_effects.py and test_skin_model.py.
"""
import math

import numpy as np
import pytest
from scipy.stats import chi2, norm

from sim_bridge.bottle.skin import ReadoutConfig, SkinConfig, SkinEmulator
from tactile_servo.core.skin_layout import SkinCalibration, SkinLayout
from tactile_servo.paths import resolve_config_path

RATE = 250.0  # the bottle experiments' scan rate
P = 1e-6  # two-sided failure probability of each statistical bound for a correct emulator
Z = norm.isf(P / 2)  # ~4.9 standard errors


@pytest.fixture(scope="module")
def calibration():
    layout = SkinLayout.load(resolve_config_path("skin/forearm_layout.yaml"))
    return SkinCalibration.load(resolve_config_path("skin/forearm_calibration.csv"), layout)


def skin_with(calibration, seed=5, **effects) -> SkinEmulator:
    """Every effect off (no noise, gain 1, no quantisation, no dead tactels), ``effects`` on."""
    off = SkinConfig().noise_free()
    readout = ReadoutConfig(**{**vars(off.readout), "dead_from_calibration": False, **effects})
    config = SkinConfig(foam=off.foam, scan=off.scan, readout=readout)
    config.scan.frame_rate_hz = RATE
    return SkinEmulator(calibration, config, 1.0 / (4 * RATE), (-1.0, 1.0, -1.0, 1.0), seed)


def nominal_counts(skin: SkinEmulator, force_n: np.ndarray) -> np.ndarray:
    """Counts of the nominal response (gain 1): what the driver inverts."""
    rc = skin.config.readout
    xg = (np.asarray(force_n, dtype=float) / rc.half_scale_force_n) ** rc.response_exponent
    return rc.full_scale * xg / (1.0 + xg)


def counts_over_frames(skin: SkinEmulator, force_n: np.ndarray, frames: int) -> np.ndarray:
    """(frames, tactels) read-out counts minus the noise-free counts of ``force_n``."""
    truth = nominal_counts(skin, force_n)
    return np.array([nominal_counts(skin, skin.read_out(force_n)) - truth
                     for _ in range(frames)])


def chi2_band(dof: int) -> tuple[float, float]:
    """Bounds on (sample variance / true variance) for ``dof`` degrees of freedom."""
    return chi2.ppf(P / 2, dof) / dof, chi2.isf(P / 2, dof) / dof


def test_the_white_noise_std_is_the_configured_one_and_new_each_frame(calibration):
    sigma = 25.0
    skin = skin_with(calibration, noise_counts=sigma, quantize=True)
    load = np.full(skin.n, skin.config.readout.half_scale_force_n)  # mid-scale: no clipping
    r = counts_over_frames(skin, load, 400)
    assert np.abs(r).max() < 2047  # never near either end of the range
    # quantised to whole counts: the rounding adds a uniform error of variance 1/12
    expected = sigma**2 + 1.0 / 12.0
    # zero mean is known (the noise-free counts are subtracted), so N = frames x tactels
    # degrees of freedom: N s^2 / sigma^2 is chi-square with N dof
    lo, hi = chi2_band(r.size)
    assert lo < np.mean(r**2) / expected < hi
    assert abs(r.mean()) < Z * math.sqrt(expected / r.size)
    # white: consecutive frames uncorrelated (the standard error of a lag-1 correlation of
    # independent samples is 1/sqrt(N))
    lag1 = np.sum(r[1:] * r[:-1]) / np.sum(r[:-1] ** 2)
    assert abs(lag1) < Z / math.sqrt(r[1:].size)
    # and not one value for the whole sheet (per tactel, not common mode)
    assert abs(np.corrcoef(r[:, 10], r[:, 400])[0, 1]) < Z / math.sqrt(r.shape[0])


def test_the_drift_is_an_ar1_with_the_configured_coefficient_and_stationary_variance(
        calibration):
    drift, tau = 60.0, 0.05
    skin = skin_with(calibration, drift_counts=drift, drift_time_constant_s=tau)
    load = np.full(skin.n, skin.config.readout.half_scale_force_n)
    z = counts_over_frames(skin, load, 3000)  # 12 s: 240 correlation times per tactel
    frames, n = z.shape
    phi = math.exp(-1.0 / (RATE * tau))  # the AR(1) coefficient the configuration implies
    innovation = drift * math.sqrt(1.0 - phi**2)  # sigma of z_k+1 = phi z_k + sigma e_k

    # lag-1 autocorrelation, pooled over independent tactels (zero mean known): its standard
    # error is sqrt((1 - phi^2) / N); the estimator's small-sample bias (about -2 phi / frames
    # per series, 6e-4 here) is added to the bound
    phi_hat = np.sum(z[1:] * z[:-1]) / np.sum(z[:-1] ** 2)
    pairs = (frames - 1) * n
    assert phi_hat == pytest.approx(phi, abs=Z * math.sqrt((1 - phi**2) / pairs)
                                    + 2 * phi / frames)
    # the innovations with the configured coefficient are white with variance sigma^2:
    # chi-square with (frames - 1) x tactels dof
    e = z[1:] - phi * z[:-1]
    lo, hi = chi2_band(e.size)
    assert lo < np.mean(e**2) / innovation**2 < hi
    # stationary variance sigma^2 / (1 - phi^2) (= drift^2) from the first frame on (the
    # emulator starts the drift stationary). Samples of an AR(1) are correlated: the variance
    # of the mean of z^2 is 2 var^2 (1 + phi^2) / ((1 - phi^2) N)
    stationary = innovation**2 / (1.0 - phi**2)
    assert stationary == pytest.approx(drift**2)
    rel = Z * math.sqrt(2 * (1 + phi**2) / ((1 - phi**2) * z.size))
    assert np.mean(z**2) == pytest.approx(stationary, rel=rel)
    first = z[0]  # one sample per tactel, independent: chi-square with n dof
    lo, hi = chi2_band(n)
    assert lo < np.mean(first**2) / stationary < hi


def test_the_gain_mismatch_is_a_static_per_tactel_gain_with_the_configured_spread(calibration):
    std = 0.10
    # 25 seeded sheets: enough tactels (25 x 705 dof) to tell a 10 % error in the spread
    skins = [skin_with(calibration, seed=s, gain_mismatch_std=std) for s in range(1, 26)]
    gains = []
    for skin in skins:
        light, heavy = np.full(skin.n, 0.2), np.full(skin.n, 2.0)
        g = skin.read_out(light) / 0.2
        # a gain on the force ahead of the response: the same factor at any load and in
        # every frame (static), as the driver inverts the nominal response
        assert np.allclose(skin.read_out(heavy) / 2.0, g, rtol=1e-9)
        assert np.allclose(skin.read_out(light) / 0.2, g, rtol=1e-12)
        gains.append(g)
    gains = np.array(gains)
    assert not np.allclose(gains[0], gains[1])  # seeded: each seed its own mismatch
    again = skin_with(calibration, seed=1, gain_mismatch_std=std).read_out(np.full(skins[0].n,
                                                                                 0.2)) / 0.2
    assert np.array_equal(again, gains[0])
    # spread: sample variance about each sheet's mean, (n - 1) dof per sheet (the clip at a
    # gain of 0.2 lies 8 std away and plays no part)
    dof = gains.shape[0] * (gains.shape[1] - 1)
    lo, hi = chi2_band(dof)
    s2 = np.sum((gains - gains.mean(axis=1, keepdims=True)) ** 2) / dof
    assert lo < s2 / std**2 < hi
    lo1, hi1 = chi2_band(gains.shape[1] - 1)  # each sheet alone too (705 dof)
    assert all(lo1 < g.var(ddof=1) / std**2 < hi1 for g in gains)
    assert abs(gains.mean() - 1.0) < Z * std / math.sqrt(gains.size)  # unbiased around 1


def test_readings_above_full_scale_read_exactly_full_scale(calibration):
    """The ADC clips the counts at full scale (2^bits - 1) before the driver's inverse: a load
    beyond the range, or one that noise and crosstalk push beyond it, reads exactly the
    full-scale force, never more."""
    for quantize in (False, True):
        skin = skin_with(calibration, quantize=quantize)
        full = skin.config.readout.full_scale
        full_force = skin.counts_to_force(np.array([full]))[0]
        assert np.isfinite(full_force) and full_force > 1e3  # ~20 kN at the default response
        loads = np.geomspace(2 * full_force, 1e9, skin.n)
        assert np.all(skin.read_out(loads) == full_force)
        below = skin.counts_to_force(np.array([full - 3.0]))[0]
        assert 0 < skin.read_out(np.full(skin.n, below))[0] < full_force  # not all clipped

    # noise and the previous row's crosstalk add counts beyond full scale: with 10 % of a full
    # row (410 counts) against a white noise of 25 counts, a tactel read after a loaded one is
    # beyond full scale in every frame and reads exactly full scale; the tactels with nothing
    # read before them sit around full scale and read it in part of the frames
    skin = skin_with(calibration, quantize=True, noise_counts=25.0, scan_crosstalk=0.1)
    full_force = skin.counts_to_force(np.array([skin.config.readout.full_scale]))[0]
    load = np.full(skin.n, 10 * full_force)
    readings = np.array([skin.read_out(load) for _ in range(200)])
    after = skin._previous >= 0
    assert np.all(readings[:, after] == full_force)
    first = readings[:, ~after]
    assert first.max() == full_force and 0.2 < np.mean(first == full_force) < 0.8
