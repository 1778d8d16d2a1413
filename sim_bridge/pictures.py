"""``world_pictures [--out DIR]``: a picture of each simulated world, rendered headless by
PyBullet's TinyRenderer: paper 000's arm with the skinned forearm and the bottle on it
(``world_bottle.png``), paper 001's pad robot over an abacus-like object (``world_pad.png``).
The worlds are the simulators' own, built from their default configurations at their start."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pybullet

from sim_bridge.bottle.simulation import BottleSimulation, BottleSimulationConfig
from sim_bridge.pad.simulation import PadSimulation, PadSimulationConfig

__all__ = ["render", "main"]

WIDTH, HEIGHT = 960, 640


def render(sim, target: list[float], distance: float, yaw: float, pitch: float) -> np.ndarray:
    """An RGB image (HEIGHT, WIDTH, 3) of a bullet client ``sim``, looking at ``target`` [m]."""
    view = sim.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0.0, 2)
    projection = sim.computeProjectionMatrixFOV(40.0, WIDTH / HEIGHT, 0.01, 10.0)
    _, _, rgba, _, _ = sim.getCameraImage(WIDTH, HEIGHT, view, projection,
                                          lightDirection=[1.0, -1.0, 2.0],
                                          renderer=pybullet.ER_TINY_RENDERER)
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (HEIGHT, WIDTH, 4))[:, :, :3]


def _save(image: np.ndarray, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(WIDTH / 100, HEIGHT / 100 + 0.4), constrained_layout=True)
    ax.imshow(image)
    ax.set_axis_off()
    ax.set_title(title, fontsize=10)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="world_pictures", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="docs/img", help="folder for the PNGs (docs/img)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bottle = BottleSimulation(BottleSimulationConfig())
    try:
        world = bottle.world
        centre = list(world.sim.getBasePositionAndOrientation(world.bottle)[0])
        _save(render(world.sim, centre, 1.2, 35.0, -25.0), out / "world_bottle.png",
              "paper 000: the 7-DoF arm, its skinned forearm (706 tactels) and the bottle on it")
    finally:
        bottle.close()
    pad = PadSimulation(PadSimulationConfig())
    try:
        world = pad.world
        centre = list(world.sim.getLinkState(world.robot, world.pad_link)[0])  # the pad
        _save(render(world.sim, centre, 0.22, 50.0, -30.0), out / "world_pad.png",
              "paper 001: the 3-DoF pad robot (40 barometric tactels) over an abacus-like object")
    finally:
        pad.close()
    print(f"wrote {out / 'world_bottle.png'} and {out / 'world_pad.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
