"""Layout and calibration files of the forearm skin."""
import numpy as np
import pytest

from tactile_servo.core.skin_layout import (LayoutError, SkinCalibration, SkinLayout,
                                            make_calibration)
from tactile_servo.paths import resolve_config_path


@pytest.fixture(scope="module")
def layout():
    return SkinLayout.load(resolve_config_path("skin/forearm_layout.yaml"))


def test_forearm_layout_has_the_papers_706_tactels_at_5_mm(layout):
    assert layout.count == 706
    assert (layout.rows, layout.cols) == (45, 16)
    assert layout.pitch_m == 0.005
    assert layout.mask.sum() == 706 and (~layout.mask).sum() == 14  # chamfered wrist end
    assert layout.scan_controllers == 3


def test_image_and_vector_round_trip(layout):
    v = np.arange(layout.count, dtype=np.float32)
    img = layout.to_image(v)
    assert img.shape == (45, 16) and img[~layout.mask].sum() == 0
    assert np.array_equal(layout.from_image(img), v)


def test_three_controllers_scan_blocks_of_rows_in_parallel(layout):
    period = 1 / 300
    offsets = layout.row_sample_offsets(period)
    blocks = layout.scan_blocks()
    assert [len(b) for b in blocks] == [15, 15, 15]
    for block in blocks:
        assert np.allclose(offsets[list(block)], np.arange(15) * period / 15)
    assert offsets.max() < period


def test_shipped_calibration_matches_layout_with_mounting_errors(layout):
    cal = SkinCalibration.load(resolve_config_path("skin/forearm_calibration.csv"), layout)
    err = np.linalg.norm(cal.xy - layout.nominal_xy(), axis=1)
    assert 1e-4 < err.mean() < 5e-3  # millimetre-scale mounting error, not the nominal grid
    assert cal.dead.sum() == 3


def test_calibration_round_trip_and_errors(tmp_path, layout):
    cal = make_calibration(layout, seed=5)
    f = tmp_path / "cal.csv"
    f.write_text(cal.to_csv("test"))
    back = SkinCalibration.load(f, layout)
    assert np.allclose(back.positions_m, cal.positions_m, atol=1e-7)
    assert np.array_equal(back.dead, cal.dead)
    lines = f.read_text().splitlines()
    f.write_text("\n".join(lines[:-1]))
    with pytest.raises(LayoutError, match="missing"):
        SkinCalibration.load(f, layout)
    assert lines[2].startswith("0,0,0,")
    f.write_text("\n".join(lines[:2] + ["0,0,7," + lines[2][6:]] + lines[3:]))
    with pytest.raises(LayoutError, match="row/col"):
        SkinCalibration.load(f, layout)


def test_malformed_layout_names_the_field(tmp_path):
    f = tmp_path / "l.yaml"
    f.write_text("name: x\npitch_m: 0.005\norigin_m: [0, 0]\nmask: |\n  ##\n  #\n")
    with pytest.raises(LayoutError, match="'mask'"):
        SkinLayout.load(f)
    f.write_text("name: x\norigin_m: [0, 0]\nmask: |\n  ##\n")
    with pytest.raises(LayoutError, match="'pitch_m'"):
        SkinLayout.load(f)


def test_subdivided_layout_keeps_the_area(layout):
    fine = layout.subdivided(4)
    assert fine.count == 706 * 16
    assert np.allclose(fine.nominal_xy().mean(axis=0), layout.nominal_xy().mean(axis=0))
    assert fine.pitch_m == pytest.approx(layout.pitch_m / 4, rel=1e-12)
    assert (fine.rows, fine.cols) == (4 * layout.rows, 4 * layout.cols)
    assert fine.count * fine.pitch_m ** 2 == pytest.approx(layout.count * layout.pitch_m ** 2)
    # each 5 mm cell becomes the 4 x 4 cells that tile it: centres at -3/8, -1/8, 1/8, 3/8 of
    # the pitch about the coarse centre (an origin shifted the wrong way or by the wrong amount
    # puts them off the cell)
    offsets = (np.arange(4) + 0.5) / 4 - 0.5
    d = np.stack(np.meshgrid(offsets, offsets, indexing="ij"), axis=-1).reshape(-1, 2)
    expected = (layout.nominal_xy()[:, None, :] + layout.pitch_m * d[None]).reshape(-1, 2)
    order = lambda xy: xy[np.lexsort((xy[:, 1].round(9), xy[:, 0].round(9)))]
    np.testing.assert_allclose(order(fine.nominal_xy()), order(expected), rtol=0, atol=1e-12)
    assert layout.subdivided(1) is layout
