"""Where the package's installed data lives (``config/``, ``urdf/``), in every kind of install.

Order: the ament index (colcon or apt install: ``share/tactile_servo``), then ``share/`` of the
running Python prefix (``pip install .``), then the source tree (``pip install -e .``, which does
not install ``data_files``). No ROS import: ament_index_python is used only if present.
"""
from __future__ import annotations

import sys
from pathlib import Path

PACKAGE = "tactile_servo"
SOURCE_ROOT = Path(__file__).resolve().parents[1]
# share/tactile_servo/<folder> -> where that folder is in the source tree (setup.py installs them)
SOURCE_DIRS = {"config": SOURCE_ROOT / "config", "urdf": SOURCE_ROOT / "sim_bridge" / "urdf"}


def _share_candidates() -> list[Path]:
    out = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            out.append(Path(get_package_share_directory(PACKAGE)))
        except (PackageNotFoundError, LookupError, ValueError, OSError):
            pass
    except ImportError:
        pass
    out.append(Path(sys.prefix) / "share" / PACKAGE)
    return out


def share_dir(folder: str) -> Path:
    """The package's installed ``share/tactile_servo/<folder>`` (``config`` or ``urdf``)."""
    for share in _share_candidates():
        if (share / folder).is_dir():
            return share / folder
    if SOURCE_DIRS[folder].is_dir():
        return SOURCE_DIRS[folder]
    raise FileNotFoundError(f"no {folder}/ folder of {PACKAGE} found in "
                            f"{[str(p) for p in _share_candidates()]} or {SOURCE_DIRS[folder]}")


def config_dir() -> Path:
    """The package's config/ folder."""
    return share_dir("config")


def resolve_config_path(path: str | Path) -> Path:
    """An absolute path as is; a relative one inside the package's config/ folder.

    A relative path that exists from the working directory is taken from there first, so users
    can point at their own files with ordinary relative paths; a leading ``config/`` is the
    package's config folder (so the README's ``config/experiments/...`` works from anywhere).
    """
    path = Path(path)
    if path.is_absolute() or path.exists():
        return path
    if path.parts and path.parts[0] == "config":  # "config/experiments/x.yaml" from anywhere
        path = Path(*path.parts[1:])
    return config_dir() / path


def config_relative(path: str | Path) -> str:
    """``path`` as the experiments name it: relative to ``config/`` when it is in there (a
    record then names no folder of the machine that made it), else as given."""
    try:
        return Path(path).resolve().relative_to(config_dir().resolve()).as_posix()
    except ValueError:
        return str(path)
