"""Where a run's data product came from, with no machine path in it (no ROS)."""
from __future__ import annotations

import functools
import subprocess
from importlib.metadata import PackageNotFoundError, version

from tactile_servo.paths import SOURCE_ROOT

__all__ = ["run_source"]


@functools.lru_cache(maxsize=1)
def _code_version() -> str:
    """The commit of the source tree this runs from (``git describe``), else the installed
    version: what a data product records as the code that made it."""
    try:
        out = subprocess.run(["git", "-C", str(SOURCE_ROOT), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, timeout=10)
        if out.returncode == 0 and out.stdout.strip():
            return f"commit {out.stdout.strip()}"
    except (OSError, subprocess.SubprocessError):
        pass
    try:
        return f"version {version('tactile_servo')}"
    except PackageNotFoundError:
        return "version unknown"


def run_source(driver: str, experiment: str, seed: int) -> str:
    """Where a data product came from, with no machine path in it: the driver, experiment,
    seed and the code's commit, e.g. "graph run of bottle_ddmpc_collect seed 7, commit
    a1b2c3d"."""
    return f"{driver} run of {experiment} seed {seed}, {_code_version()}"


