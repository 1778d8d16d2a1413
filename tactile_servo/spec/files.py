"""Reading the files a node parameter names: a file that is missing or cannot be used is a
ConfigError naming the parameter (relative paths: the working directory, else the package's
config/, :func:`tactile_servo.paths.resolve_config_path`)."""
from __future__ import annotations

from typing import Callable, TypeVar

from tactile_servo.core.config import ConfigError
from tactile_servo.paths import resolve_config_path

__all__ = ["load_named_file"]

T = TypeVar("T")


def load_named_file(load: Callable[..., T], path_param: str, param_name: str, what: str,
                    errors: tuple[type[Exception], ...]) -> T:
    """``load(path)`` of the file parameter ``param_name`` names (``path_param``);
    ``errors`` (the loader's own, and a missing file) become a ConfigError saying it must be
    ``what``."""
    try:
        return load(resolve_config_path(path_param))
    except (*errors, FileNotFoundError) as exc:
        raise ConfigError(param_name, path_param, f"a readable {what} ({exc})") from exc
