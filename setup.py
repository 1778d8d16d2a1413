"""ament_python package tactile_servo (also installable with plain pip)."""
import runpy
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "tactile_servo"
HERE = Path(__file__).parent


def share_data_files():
    """Install config/ (recursively) to share/tactile_servo/config, the robot descriptions
    (sim_bridge/urdf) to share/tactile_servo/urdf, where tactile_servo.paths finds them, and
    the launch files to share/tactile_servo/launch."""
    out = {}
    for path in sorted((HERE / "config").rglob("*")):
        if path.is_file():
            dest = Path("share", PACKAGE, path.parent.relative_to(HERE))
            out.setdefault(str(dest), []).append(str(path.relative_to(HERE)))
    out[str(Path("share", PACKAGE, "urdf"))] = sorted(
        str(p.relative_to(HERE)) for p in (HERE / "sim_bridge" / "urdf").glob("*.urdf"))
    # ros2 launch tactile_servo <name>.launch.xml
    out[str(Path("share", PACKAGE, "launch"))] = sorted(
        str(p.relative_to(HERE)) for p in (HERE / "launch").glob("*.launch.xml"))
    return list(out.items())


# ros2 run tactile_servo <node>: a console script per node, from the one list of them
NODES = runpy.run_path(str(HERE / PACKAGE / "nodes" / "registry.py"))["NODES"]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*", "sim_bridge", "sim_bridge.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        *share_data_files(),
    ],
    python_requires=">=3.10",
    install_requires=[
        "numpy>=1.24",
        "scipy>=1.10",
        "pyyaml",
        "pybullet>=3.2.5",
        "pin>=2.7",
        "proxsuite>=0.6",
        "daqp>=0.7",  # the DDMPC's second QP solver (ddmpc.solver: daqp)
        "mcap>=1.1",
        "matplotlib>=3.6",
        "tqdm",
        "dask[distributed]>=2024.1",  # sweeps: runs as tasks on a local or remote cluster
        "optuna>=3.0",  # sweeps: the Bayesian search (ask-and-tell)
        "foxglove-sdk>=0.30",  # the live view: tactile_foxglove_bridge's WebSocket server
        "rosbags>=0.9.19",  # tf2_msgs/TFMessage serialised by its typestore (/tf, /tf_static)
        "threadpoolctl>=3.1",  # node processes: BLAS on one thread (ros/node_main.py)
    ],
    extras_require={
        # ROS 2 Jazzy from PyPI wheels; machines with an apt ROS install skip this extra.
        "ros": [
            "ros-jazzy-rclpy",
            "ros-jazzy-common-interfaces",
            "ros-jazzy-rmw-fastrtps-cpp",
        ],
        "test": [
            "pytest>=7",
            "mcap-ros2-support>=0.5",  # an independent bag reader (with rosbags')
            "websockets>=15",  # a Foxglove WebSocket client for the bridge's test
            "colcon-common-extensions",
            "osqp>=1.0",  # an independent QP solver to check the DDMPC's against
            "cvxpy>=1.4",  # the straightforward DDMPC formulation (bench ddmpc, its test)
            "hypothesis>=6",  # the fuzzed inputs: command lines, experiment files
        ],
        # tactile-servo bench profile: each node process sampled from outside
        "profile": ["py-spy>=0.3"],
    },
    zip_safe=True,
    maintainer="tactile_servo developers",
    maintainer_email="tactile-servo@example.org",
    description="Tactile servoing on a simulated robot skin (ROS 2 Jazzy, Python).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            *(f"{name} = {entry.module}:main" for name, entry in NODES.items()),
            "tactile-servo = tactile_servo.cli:main",
            # the worlds' pictures (PyBullet: beside the simulators, not in tactile_servo)
            "world_pictures = sim_bridge.pictures:main",
            # several nodes in one process (the runner's --layout single-process)
            "graph_container = tactile_servo.nodes.graph_container:main",
        ],
    },
)
