"""Typed, validated configuration dataclasses shared by the core and the nodes.

Every tunable value of the project is a field of a dataclass declared with :func:`param`, which
records its unit, allowed range or choices and a one-line description. The same metadata drives

* :func:`validate`: core users get a :class:`ConfigError` naming the field and its allowed range;
* the ROS layer (``tactile_servo.ros.params``): each field becomes a declared ROS parameter with a
  descriptor (range, description), so ``--params-file`` values are checked the same way.

Nested dataclasses become dotted parameter names (``skin.readout.noise_counts``).
No ROS import here.
"""
from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any, Iterator

__all__ = ["ConfigError", "param", "validate", "flatten", "from_flat", "ParamInfo", "to_ros_yaml",
           "live_names", "check_live_change", "flatten_params", "nest_params",
           "is_wildcard_section"]


class ConfigError(ValueError):
    """A configuration value is invalid; ``name`` is the dotted parameter name."""

    def __init__(self, name: str, value: Any, allowed: str):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"parameter '{name}' = {value!r} is invalid: allowed {allowed}")

    def __reduce__(self):  # a worker process's error reaches its pool whole
        return type(self), (self.name, self.value, self.allowed)

    def with_prefix(self, prefix: str) -> "ConfigError":
        """The same error for a config nested under ``prefix`` (e.g. ``'sim.'``)."""
        return ConfigError(prefix + self.name, self.value, self.allowed)


def param(default: Any, doc: str, *, unit: str = "", low: float | None = None,
          high: float | None = None, choices: tuple | None = None, integer: bool = False,
          live: bool = False):
    """A dataclass field with unit, range/choices and description.

    ``low``/``high`` are inclusive bounds, applied element-wise to list values. ``live``: safe
    to change while running (a gain, a reference, a limit the algorithm reads at every step);
    the others are structural and read-only once a node runs.
    """
    meta = {"doc": doc, "unit": unit, "low": low, "high": high, "choices": choices,
            "integer": integer, "live": live}
    if isinstance(default, list):
        return field(default_factory=lambda d=tuple(default): list(d), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class ParamInfo:
    """One flattened leaf parameter."""

    name: str
    value: Any
    type: type
    doc: str
    unit: str
    low: float | None
    high: float | None
    choices: tuple | None
    integer: bool
    live: bool = False

    def allowed(self) -> str:
        if self.type is bool:
            return "true or false"
        if self.type is str and self.choices is None:
            return "a string"
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        unit = f" {self.unit}" if self.unit else ""
        return f"[{lo}, {hi}]{unit}"

    def description(self) -> str:
        unit = f" [{self.unit}]" if self.unit else ""
        live = " (live: settable while running)" if self.live else ""
        return f"{self.doc}{unit}{live}"


def _field_type(cls: type, f: dataclasses.Field) -> type:
    hints = typing.get_type_hints(cls)
    return hints[f.name]


def flatten(obj_or_cls: Any, prefix: str = "") -> Iterator[ParamInfo]:
    """Yield every leaf parameter of a config dataclass (instance or class) with dotted names."""
    cls = obj_or_cls if isinstance(obj_or_cls, type) else type(obj_or_cls)
    instance = None if isinstance(obj_or_cls, type) else obj_or_cls
    if instance is None:
        instance = cls()
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        value = getattr(instance, f.name)
        if dataclasses.is_dataclass(value):
            yield from flatten(value, name + ".")
            continue
        m = f.metadata
        if "doc" not in m:
            raise TypeError(f"{cls.__name__}.{f.name} must be declared with param()")
        yield ParamInfo(name, value, _field_type(cls, f), m["doc"], m["unit"], m["low"], m["high"],
                        m["choices"], m["integer"], m.get("live", False))


def live_names(obj_or_cls: Any) -> list[str]:
    """The dotted names of a config's parameters that may change while running."""
    return [i.name for i in flatten(obj_or_cls) if i.live]


def check_live_change(old: Any, new: Any) -> Any:
    """``new`` if it differs from ``old`` only in live parameters; ConfigError naming the first
    structural parameter that changed otherwise."""
    before = {i.name: i.value for i in flatten(old)}
    for info in flatten(new):
        if not info.live and info.value != before[info.name]:
            raise ConfigError(info.name, info.value, f"{before[info.name]!r} only: structural, "
                              f"read-only while running")
    return new


def _element_type(info: ParamInfo) -> type:
    if typing.get_origin(info.type) is list:
        return typing.get_args(info.type)[0]
    return info.type


def _check_scalar(info: ParamInfo, name: str, v: Any) -> None:
    elem = _element_type(info)
    if elem is bool:
        if not isinstance(v, bool):
            raise ConfigError(name, v, "true or false")
        return
    if elem is str:
        if not isinstance(v, str):
            raise ConfigError(name, v, "a string")
        if info.choices is not None and v not in info.choices:
            raise ConfigError(name, v, info.allowed())
        return
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(name, v, f"a {elem.__name__} number {info.allowed()}")
    if not math.isfinite(v):
        raise ConfigError(name, v, "a finite number " + info.allowed())
    if (info.integer or elem is int) and int(v) != v:
        raise ConfigError(name, v, "an integer " + info.allowed())
    if (info.low is not None and v < info.low) or (info.high is not None and v > info.high):
        raise ConfigError(name, v, info.allowed())
    if info.choices is not None and v not in info.choices:
        raise ConfigError(name, v, info.allowed())


def validate(cfg: Any) -> Any:
    """Check every leaf of ``cfg`` against its declared range; return ``cfg``.

    Raises :class:`ConfigError` naming the first offending parameter. Dataclasses may add a
    ``check()`` method for cross-field rules (naming fields relative to themselves); it is
    called after the leaf checks.
    """
    for info in flatten(cfg):
        if typing.get_origin(info.type) is list:
            if not isinstance(info.value, (list, tuple)):
                raise ConfigError(info.name, info.value, f"a list {info.allowed()}")
            for i, v in enumerate(info.value):
                _check_scalar(info, f"{info.name}[{i}]", v)
        else:
            _check_scalar(info, info.name, info.value)
    _run_checks(cfg)
    return cfg


def _run_checks(cfg: Any, prefix: str = "") -> None:
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v):
            _run_checks(v, f"{prefix}{f.name}.")
    check = getattr(cfg, "check", None)
    if callable(check):
        try:
            check()
        except ConfigError as exc:  # check() names fields relative to its own dataclass
            raise exc.with_prefix(prefix) from exc


def from_flat(cls: type, values: dict[str, Any], prefix: str = "") -> Any:
    """Build a validated ``cls`` instance from dotted names; missing names keep their defaults."""
    kwargs = {}
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        ftype = _field_type(cls, f)
        if dataclasses.is_dataclass(ftype):
            kwargs[f.name] = from_flat(ftype, values, name + ".")
        elif name in values:
            v = values[name]
            if ftype is float and isinstance(v, int) and not isinstance(v, bool):
                v = float(v)
            if typing.get_origin(ftype) is list:
                if not isinstance(v, (list, tuple)):
                    raise ConfigError(name, v, "a list")
                v = list(v)
                if typing.get_args(ftype) == (float,):
                    v = [float(x) if isinstance(x, int) and not isinstance(x, bool) else x
                         for x in v]
            kwargs[f.name] = v
    obj = cls(**kwargs)
    if not prefix:
        validate(obj)
    return obj


def _yaml_literal(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_yaml_literal(x) for x in v) + "]"
    return repr(v)


def to_ros_yaml(cfg_or_cls: Any, node_name: str, header: str = "") -> str:
    """A ROS 2 parameter file holding every parameter of ``cfg_or_cls``, each with its
    description and allowed range as a comment."""
    import textwrap

    out = [f"# {line}" for line in header.splitlines()]
    out += [f"{node_name}:", "  ros__parameters:"]
    previous: list[str] = []
    for info in flatten(cfg_or_cls):
        *groups, leaf = info.name.split(".")
        common = 0
        while common < min(len(previous), len(groups)) and previous[common] == groups[common]:
            common += 1
        for depth in range(common, len(groups)):
            out.append("    " + "  " * depth + groups[depth] + ":")
        previous = groups
        indent = "    " + "  " * len(groups)
        comment = f"{info.description()}; allowed {info.allowed()}"
        out += [f"{indent}# {line}" for line in textwrap.wrap(comment, 98 - len(indent))]
        out.append(f"{indent}{leaf}: {_yaml_literal(info.value)}")
    return "\n".join(out) + "\n"


def flatten_params(tree: dict, prefix: str = "") -> dict[str, Any]:
    """Nested parameter dicts -> dotted names (what ROS does with a params file). An empty
    group is refused: in place of a value it would set nothing, and the default would run."""
    out = {}
    for key, value in (tree or {}).items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            if not value:
                raise ConfigError(name, value, "a value, or a group of parameters (an empty "
                                  "group sets nothing)")
            out.update(flatten_params(value, name + "."))
        else:
            out[name] = value
    return out


def nest_params(dotted: dict[str, Any]) -> dict:
    """Dotted names -> nested dicts (the inverse of :func:`flatten_params`; tuples as lists)."""
    tree: dict = {}
    for name, value in dotted.items():
        *parents, leaf = name.split(".")
        branch = tree
        for key in parents:
            branch = branch.setdefault(key, {})
        branch[leaf] = list(value) if isinstance(value, tuple) else value
    return tree


def is_wildcard_section(name: str) -> bool:
    """A parameter-file section that names nodes by pattern (``/**``, ``/**/pid_*``): ROS applies
    it to every node that matches, so a node may not declare all of its keys."""
    return "*" in str(name)
