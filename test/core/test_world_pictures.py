"""The worlds' pictures (sim_bridge.pictures): both rendered, neither blank, as the README
shows them."""
import numpy as np
from PIL import Image

from sim_bridge.pictures import HEIGHT, WIDTH, main


def test_both_worlds_are_drawn(tmp_path):
    assert main(["--out", str(tmp_path)]) == 0
    for name in ("world_bottle.png", "world_pad.png"):
        image = np.asarray(Image.open(tmp_path / name).convert("RGB"))
        assert image.shape[0] >= HEIGHT and image.shape[1] >= WIDTH * 0.9
        # more than a background: the bodies' own colours cover a good part of it
        background = np.all(image > 240, axis=2)
        assert 0.05 < 1.0 - background.mean() < 0.9, name
