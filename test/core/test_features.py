"""Feature extraction (eq. 1-3) and NCC, on synthetic and simulated frames."""
import math

import numpy as np
import pytest

from sim_bridge.bottle.simulation import BottleSimulation, BottleSimulationConfig
from sim_bridge.bottle.skin import ContactPatch, SkinConfig, SkinEmulator
from tactile_servo.core.bottle.features import ContactExtractor, FeatureConfig, FrameError
from tactile_servo.core.bottle.velocity import VelocityEstimator, VelocityFilterConfig, fir_lowpass
from tactile_servo.core.pad.ncc import normalized_cross_correlation
from tactile_servo.core.skin_layout import SkinCalibration, SkinLayout
from tactile_servo.paths import resolve_config_path

PERIOD = 1 / 300


@pytest.fixture(scope="module")
def calibration():
    layout = SkinLayout.load(resolve_config_path("skin/forearm_layout.yaml"))
    return SkinCalibration.load(resolve_config_path("skin/forearm_calibration.csv"), layout)


def extractor(calibration, **cfg):
    layout = calibration.layout
    offsets = layout.row_sample_offsets(PERIOD)[layout.cell_index[0]]
    return ContactExtractor(calibration, FeatureConfig(**cfg), offsets)


def line_image(calibration, x, force=4.9):
    em = SkinEmulator(calibration, SkinConfig().noise_free(), 1 / 1200, (0, 0.27, -0.04, 0.04), 0)
    f = em.contact_forces([ContactPatch(np.array([x, -0.04]), np.array([x, 0.04]), force)])
    return calibration.layout.to_image(f)


def test_region_excludes_a_noise_blob_and_dead_tactels(calibration):
    ex = extractor(calibration)
    img = line_image(calibration, 0.10)
    clean = ex.extract(0.0, img)
    img[40, 2] = img[40, 3] = 0.5  # a blob far from the contact, above threshold
    blob = ex.extract(0.0, img)
    assert blob.position_m == pytest.approx(clean.position_m, abs=1e-12)
    assert clean.in_contact and clean.position_m == pytest.approx(0.10, abs=1e-4)
    dead_cells = calibration.layout.to_image(calibration.dead.astype(np.float32)) > 0.5
    img2 = line_image(calibration, 0.10)
    img2[dead_cells] = 100.0  # a dead tactel's reading is ignored, whatever it says
    assert ex.extract(0.0, img2).position_m == pytest.approx(clean.position_m, abs=1e-12)


def test_no_contact_and_contact_thresholds(calibration):
    ex = extractor(calibration, min_force_n=2.0)
    f = ex.extract(1.0, np.zeros((45, 16), dtype=np.float32))
    assert not f.in_contact and math.isnan(f.position_m) and f.stamp_s == 1.0
    weak = ex.extract(1.0, line_image(calibration, 0.1, force=1.5))
    # the region keeps the tactels above threshold: the kernel's tails are not in it
    assert not weak.in_contact and 0.8 * 1.5 < weak.force_n <= 1.5
    assert ex.extract(1.0, line_image(calibration, 0.1, force=2.5)).in_contact


def test_stamp_is_the_force_weighted_row_sample_time(calibration):
    ex = extractor(calibration)
    layout = calibration.layout
    rows_first_block = 0.0225 + 0.005 * 7  # centre row 7 of block 0
    f = ex.extract(2.0, line_image(calibration, rows_first_block))
    # the load sits on rows 6-8 (mostly 7), sampled 6/15 .. 8/15 of a period after the start
    assert 2.0 + 6 / 15 * PERIOD < f.stamp_s < 2.0 + 8 / 15 * PERIOD
    assert 2.0 <= f.stamp_s < 2.0 + PERIOD
    assert f.area_m2 == pytest.approx(f.region_tactels * layout.pitch_m**2)


def test_bad_frames_are_rejected_naming_the_field(calibration):
    ex = extractor(calibration)
    img = line_image(calibration, 0.1)
    img[10, 5] = np.nan
    with pytest.raises(FrameError) as err:
        ex.extract(0.0, img)
    assert err.value.field == "data"
    with pytest.raises(FrameError) as err:
        ex.extract(0.0, np.zeros((16, 45)))
    assert err.value.field == "image"


def test_simulated_frames_give_c_within_1_mm_without_noise():
    cfg = BottleSimulationConfig()
    cfg.skin = cfg.skin.noise_free()
    for c0 in (0.05, 0.13, 0.21):
        cfg.world.bottle.initial_position_m = c0
        sim = BottleSimulation(cfg)
        ex = ContactExtractor(sim.calibration, FeatureConfig(), sim.skin.sample_offsets_s)
        for _ in range(60):
            r = sim.step_frame()
        f = ex.extract(r.frame.stamp_s, sim.calibration.layout.to_image(r.frame.forces_n))
        sim.close()
        assert f.in_contact and abs(f.position_m - r.truth.position_m) < 1e-3


def test_fir_has_unit_gain_and_the_raw_difference_uses_the_stamps():
    taps = fir_lowpass(31, 10.0, 300.0)
    assert len(taps) == 32 and taps.sum() == pytest.approx(1.0)
    assert np.allclose(taps, taps[::-1])  # linear phase
    raw = VelocityEstimator(VelocityFilterConfig(kind="raw"))
    fir = VelocityEstimator(VelocityFilterConfig(kind="fir"))
    t = np.cumsum(np.full(100, PERIOD) * (1 + 0.1 * np.sin(np.arange(100))))  # uneven stamps
    c = 0.1 + 0.05 * t
    v_raw = [raw.update(ti, ci) for ti, ci in zip(t, c)]
    v_fir = [fir.update(ti, ci) for ti, ci in zip(t, c)]
    assert np.allclose(v_raw[1:], 0.05)
    assert np.allclose(v_fir[32:], 0.05)  # once the zeros of a new contact have left the window
    assert abs(v_fir[1]) < 0.001 and v_fir[16] == pytest.approx(0.025, rel=0.1)  # from rest
    with pytest.raises(FrameError):
        raw.update(t[-1], 0.1)  # stamp not increasing


def test_velocity_noise_raw_against_fir_with_default_noise():
    """Paper Fig. 4, measured: velocity from raw CoP differences against the FIR, noise on."""
    cfg = BottleSimulationConfig(seed=3)
    cfg.world.disturbance.times_s, cfg.world.disturbance.impulses_n_s = [0.3], [0.015]
    sim = BottleSimulation(cfg)
    ex = ContactExtractor(sim.calibration, FeatureConfig(), sim.skin.sample_offsets_s)
    est = {k: VelocityEstimator(VelocityFilterConfig(kind=k)) for k in ("raw", "fir")}
    err = {k: [] for k in est}
    truth = []
    for k in range(600):
        r = sim.step_frame()
        f = ex.extract(r.frame.stamp_s, sim.calibration.layout.to_image(r.frame.forces_n))
        for name, e in est.items():
            v = e.update(f.stamp_s, f.position_m)
            if k > 120:
                err[name].append(v - r.truth.velocity_m_s)
        if k > 120:
            truth.append(r.truth.velocity_m_s)
    sim.close()
    rms = {k: float(np.sqrt(np.mean(np.square(v)))) for k, v in err.items()}
    signal = float(np.sqrt(np.mean(np.square(truth))))
    print(f"\nvelocity error rms: raw {rms['raw']:.4f} m/s, FIR-31 {rms['fir']:.4f} m/s; "
          f"true velocity rms {signal:.4f} m/s")
    # raw differences: noise of the order of the signal itself; the FIR removes most of it
    # (at the price of its 15.5-frame delay, 52 ms)
    assert rms["raw"] > 0.5 * signal
    assert rms["fir"] < rms["raw"] / 3


def test_ncc():
    rng = np.random.default_rng(0)
    a = rng.random((45, 16))
    assert normalized_cross_correlation(a, a) == pytest.approx(1.0)
    assert normalized_cross_correlation(a, 3 * a + 2) == pytest.approx(1.0)
    assert normalized_cross_correlation(a, -a) == pytest.approx(-1.0)
    assert abs(normalized_cross_correlation(a, rng.random((45, 16)))) < 0.2
    assert normalized_cross_correlation(a, np.ones_like(a)) == 0.0
    with pytest.raises(FrameError):
        normalized_cross_correlation(a, a.T)
