"""The real-time profile a real-time run applies: each node's ``realtime.*`` by its role.

Roles (``config/realtime_profile.yaml``): the controller chain first (``control``), the
simulator next (``simulator``; on a real robot, the skin driver), and the recorder and the
``observers`` (the live view) at normal priority: they only watch the loop, and the middleware
queues what they read (``tactile-servo bench graph`` counts what the recorder lost). The
profile also names the layout a real-time run uses by default (and whether its containers hand
messages over directly). No ROS import.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml

from tactile_servo.core.config import ConfigError, flatten_params
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.realtime import PREFIX, RealtimeConfig, realtime_config_of

__all__ = ["RealtimeProfile", "DEFAULT_PROFILE", "NO_PROFILE", "load_profile"]

DEFAULT_PROFILE = "realtime_profile.yaml"  # under config/
NO_PROFILE = "none"
_LAYOUTS = ("processes", "single-process", "chain")  # tactile_servo.run.graph.LAYOUTS


@dataclass(frozen=True)
class RealtimeProfile:
    layout: str
    intra_process: bool
    control: RealtimeConfig
    simulator: RealtimeConfig
    observers: tuple[str, ...] = ()
    path: str = field(default="", compare=False)

    def overrides(self, nodes: list[str], simulator: str, recorder: str) -> dict[str, dict]:
        """Each node's ``realtime.*`` overrides: the simulator's, the chain's, and none (normal
        priority, the nodes' default) for the recorder and the observers."""
        out: dict[str, dict] = {}
        for node in nodes:
            if node == simulator:
                cfg = self.simulator
            elif node == recorder or node in self.observers:
                continue
            else:
                cfg = self.control
            out[node] = {PREFIX + k: v for k, v in asdict(cfg).items()}
        return out


def _role(doc: dict, role: str, path: Path) -> RealtimeConfig:
    body = doc.get(role)
    if not isinstance(body, dict):
        raise ConfigError(role, body, f"a mapping of {PREFIX}* parameters ({path})")
    try:
        return realtime_config_of({PREFIX + k: v for k, v in flatten_params(body).items()})
    except ConfigError as exc:
        raise ConfigError(f"{role}.{exc.name[len(PREFIX):]}", exc.value,
                          f"{exc.allowed} ({path})") from None


def load_profile(path: str | Path = DEFAULT_PROFILE) -> RealtimeProfile | None:
    """The profile file (relative: config/), validated (ConfigError naming the entry); None
    for ``"none"``."""
    if str(path) == NO_PROFILE:
        return None
    file = resolve_config_path(path)
    doc = yaml.safe_load(Path(file).read_text()) or {}
    known = ("layout", "intra_process", "control", "simulator", "observers")
    unknown = sorted(set(doc) - set(known))
    if unknown:
        raise ConfigError(unknown[0], doc[unknown[0]], f"one of {', '.join(known)} ({file})")
    layout = doc.get("layout", "processes")
    if layout not in _LAYOUTS:
        raise ConfigError("layout", layout, f"one of {_LAYOUTS} ({file})")
    intra = doc.get("intra_process", False)
    if not isinstance(intra, bool) or (intra and layout == "processes"):
        raise ConfigError("intra_process", intra, f"true or false; true needs layout chain or "
                          f"single-process ({file})")
    observers = doc.get("observers") or []
    if not isinstance(observers, list) or not all(isinstance(n, str) for n in observers):
        raise ConfigError("observers", observers, f"a list of node names ({file})")
    return RealtimeProfile(layout, intra, _role(doc, "control", file), _role(doc, "simulator", file),
                           tuple(observers), str(file))
