"""The skin emulator alone (no physics): foam, scan timing, read-out."""
import numpy as np
import pytest

from sim_bridge.bottle.skin import (ContactPatch, SkinConfig, SkinEmulator, line_load_density,
                                    patch_from_points)
from tactile_servo.core.bottle.features import centre_of_pressure
from tactile_servo.core.skin_layout import SkinLayout, make_calibration
from tactile_servo.paths import resolve_config_path

FOAM = (0.0, 0.27, -0.04, 0.04)
DT = 1 / 1200


@pytest.fixture(scope="module")
def calibration():
    layout = SkinLayout.load(resolve_config_path("skin/forearm_layout.yaml"))
    return make_calibration(layout, seed=11)


def emulator(calibration, config=None, seed=1):
    return SkinEmulator(calibration, config or SkinConfig().noise_free(), DT, FOAM, seed)


def across(x, force=4.9, half_width=0.04):
    return ContactPatch(np.array([x, -half_width]), np.array([x, half_width]), force)


def test_line_load_closed_form_matches_a_sum_of_point_loads():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.02, 0.02, size=(200, 2))
    a, b, sigma, force = np.array([-0.01, 0.003]), np.array([0.012, -0.004]), 0.003, 2.0
    s = np.linspace(0, 1, 20001)
    seg = a + s[:, None] * (b - a)
    d2 = ((pts[:, None, :] - seg[None]) ** 2).sum(axis=2)
    kernel = force * np.exp(-d2 / (2 * sigma**2)) / (2 * np.pi * sigma**2)
    numeric = np.trapezoid(kernel, s, axis=1)  # the load is uniform in s over [0, 1]
    closed = line_load_density(pts, a[None], b[None], [force], sigma)
    assert np.allclose(closed, numeric, rtol=1e-6, atol=1e-6 * numeric.max())
    point = line_load_density(pts, a[None], a[None], [force], sigma)
    d2 = ((pts - a) ** 2).sum(axis=1)
    assert np.allclose(point, force * np.exp(-d2 / (2 * sigma**2)) / (2 * np.pi * sigma**2))


def test_force_is_kept_on_the_sheet_and_cop_is_sub_tactel(calibration):
    em = emulator(calibration)
    for x in np.linspace(0.035, 0.235, 21):
        f = em.contact_forces([across(x)])
        if x < 0.2:  # beyond, the chamfered wrist-end rows have no tactels at their sides
            assert abs(f.sum() - 4.9) / 4.9 < 0.02, x
        c, _ = centre_of_pressure(f, calibration.xy)
        # sub-tactel: 0.1 mm inside, 1 mm (the spec) where the kernel runs off the last rows
        assert abs(c[0] - x) < (1e-4 if x <= 0.225 else 1e-3), x


def test_without_mirroring_the_edges_lose_force(calibration):
    cfg = SkinConfig().noise_free()
    cfg.foam.keep_load_on_sheet = False
    f = emulator(calibration, cfg).contact_forces([across(0.13)])
    assert f.sum() < 0.99 * 4.9


def test_many_tactels_respond_to_a_line_contact(calibration):
    f = emulator(calibration).contact_forces([across(0.13)])
    assert (f > 0.01 * f.max()).sum() >= 40  # not 2-4 spikes


def test_patch_ignores_the_force_split_between_points():
    xy = [(0.1, -0.039), (0.1, 0.0), (0.1, 0.039)]
    p1 = patch_from_points(xy, [1.2, 0.0, 3.7])
    p2 = patch_from_points(xy, [3.7, 0.0, 1.2])
    for p in (p1, p2):
        assert p.force_n == pytest.approx(4.9)
        assert sorted([p.a[1], p.b[1]]) == pytest.approx([-0.039, 0.039])
        assert p.a[0] == pytest.approx(0.1) and p.b[0] == pytest.approx(0.1)
    assert patch_from_points([], []) is None
    assert patch_from_points(xy, [0, 0, 0]) is None


def test_each_row_is_sampled_at_its_scan_time(calibration):
    em = emulator(calibration)
    ramp = np.stack([np.zeros(em.n), np.ones(em.n)])  # force ramps 0 -> 1 N over the frame
    frame = em.read_frame(0.0, ramp)
    rows, _ = calibration.layout.cell_index
    expected = calibration.layout.row_sample_offsets(1 / 300)[rows] * 300
    assert np.allclose(frame.forces_n, expected, atol=1e-9)
    assert np.allclose(frame.sample_offsets_s, expected / 300)


def test_moving_contact_is_seen_skewed(calibration):
    em = emulator(calibration)
    x0, x1 = 0.100, 0.1025  # 2.5 mm in one frame, rows 14-18 of the first block
    frame = em.read_frame(0.0, np.stack([em.contact_forces([across(x0)]),
                                         em.contact_forces([across(x1)])]))
    c, _ = centre_of_pressure(frame.forces_n, calibration.xy)
    static = centre_of_pressure(em.contact_forces([across(x0)]), calibration.xy)[0]
    assert static[0] == pytest.approx(x0, abs=1e-4)
    assert x0 < c[0] < x1  # the image mixes instants: neither start nor end


def test_noise_free_readout_inverts_the_response_exactly(calibration):
    em = emulator(calibration)
    f = np.linspace(0.0, 3.0, em.n)
    assert np.allclose(em.read_out(f), f, rtol=1e-9, atol=1e-12)


def test_response_saturates_and_noise_is_seeded(calibration):
    cfg = SkinConfig()
    a, b, c = (emulator(calibration, cfg, seed=s) for s in (3, 3, 4))
    f = np.full(a.n, 0.2)
    ra, rb, rc = a.read_out(f), b.read_out(f), c.read_out(f)
    assert np.array_equal(ra, rb) and not np.array_equal(ra, rc)
    assert np.std(ra[~a.dead]) > 0.0
    counts = a.config.readout.full_scale
    saturated = a.counts_to_force(np.array([counts, counts - 1]))
    assert np.isfinite(saturated).all() and saturated[0] >= saturated[1]


@pytest.mark.parametrize("quantize", [True, False])
def test_forces_beyond_saturation_read_full_scale_and_the_inverse_round_trips(calibration,
                                                                             quantize):
    """The response ``counts = full x^g / (1 + x^g)``, ``x = f / f_half`` (written out here from
    its documentation), reaches full scale (less half a count) at ``f_sat = f_half (2 full -
    1)^(1/g)``; every force beyond reads exactly the full-scale force, one below it less; and
    below saturation the driver's inverse takes each whole count back to itself."""
    cfg = SkinConfig().noise_free()  # gain 1, no noise, no matrix effects, no creep
    cfg.readout.quantize = quantize
    em = emulator(calibration, cfg)
    rc = cfg.readout
    full, g, half = rc.full_scale, rc.response_exponent, rc.half_scale_force_n
    f_sat = half * (2 * full - 1) ** (1 / g)
    full_scale_force = em.counts_to_force(np.array([full]))[0]
    assert full_scale_force == pytest.approx(f_sat, rel=1e-9)
    beyond = f_sat * np.geomspace(1.001, 1e6, em.n)
    assert np.all(em.read_out(beyond) == full_scale_force)  # clipped, bit for bit
    assert np.all(em.read_out(np.full(em.n, 0.99 * f_sat)) < full_scale_force)
    # every whole count below saturation, a sheet at a time: force -> counts -> force
    counts = np.arange(int(full), dtype=float)
    force = em.counts_to_force(counts)
    assert np.all(np.diff(force) > 0)  # one force per count: the inverse is invertible
    x = (force / half) ** g
    np.testing.assert_allclose(full * x / (1 + x), counts, rtol=0, atol=1e-6)
    for start in range(0, len(counts), em.n):
        f = np.zeros(em.n)
        chunk = force[start:start + em.n]
        f[:len(chunk)] = chunk
        read = em.read_out(f)[:len(chunk)]
        if quantize:  # rounded to the very count it came from: the same force to the bit
            np.testing.assert_array_equal(read, chunk)
        else:
            np.testing.assert_allclose(read, chunk, rtol=1e-9, atol=0)


def test_dead_and_stuck_tactels(calibration):
    cfg = SkinConfig().noise_free()
    cfg.readout.dead_from_calibration = True
    cfg.readout.extra_dead_tactels = [10]
    cfg.readout.stuck_tactels = [20]
    em = emulator(calibration, cfg)
    out = em.read_out(np.full(em.n, 0.3))
    assert out[10] == 0.0 and np.all(out[calibration.dead] == 0.0)
    assert out[20] == pytest.approx(em.counts_to_force(np.array([2048.0]))[0])
    assert out[0] == pytest.approx(0.3)


def test_the_inverse_response_table_equals_the_formula_for_every_count(calibration):
    """Quantised read-outs look the inverse response up in a table made by the same formula:
    bit for bit the same as evaluating it (a partially loaded sheet with the default noise)."""
    em = emulator(calibration, SkinConfig(), seed=5)
    counts = np.arange(int(em.config.readout.full_scale) + 1, dtype=float)
    assert np.array_equal(em._force_of_count, em.counts_to_force(counts))
    twin = emulator(calibration, SkinConfig(), seed=5)
    f = np.zeros(em.n)
    f[100:160] = np.linspace(0.01, 2.0, 60)  # most of the sheet unloaded
    table = em.read_out(f)
    twin.config.readout.stuck_counts = 2048.5  # not a whole count: the formula path
    formula = twin.read_out(f)
    stuck = twin._stuck_ids
    keep = np.setdiff1d(np.arange(em.n), stuck)
    assert np.array_equal(table[keep], formula[keep])
