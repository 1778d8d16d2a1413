"""Declare a config dataclass as ROS parameters (with descriptors) and read it back validated."""
from __future__ import annotations

import sys
import typing
from pathlib import Path
from typing import Any, Callable

import yaml

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException, ParameterUninitializedException)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.qos_overriding_options import QoSOverridingOptions, QoSPolicyKind

from tactile_servo.core.config import (ConfigError, ParamInfo, flatten, flatten_params, from_flat,
                                       is_wildcard_section)

__all__ = ["declare_config", "reject_unknown_parameters", "accept_live_parameters", "subscribe",
           "ConfigError"]

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}
_ARRAY_TYPES = {bool: ParameterType.PARAMETER_BOOL_ARRAY,
                int: ParameterType.PARAMETER_INTEGER_ARRAY,
                float: ParameterType.PARAMETER_DOUBLE_ARRAY,
                str: ParameterType.PARAMETER_STRING_ARRAY}


def _descriptor(info: ParamInfo) -> ParameterDescriptor:
    if typing.get_origin(info.type) is list:
        (elem,) = typing.get_args(info.type)
        ptype = _ARRAY_TYPES[elem]
    else:
        elem = info.type
        ptype = _TYPES[elem]
    d = ParameterDescriptor(description=info.description(), type=ptype,
                            read_only=not info.live,
                            additional_constraints=f"allowed: {info.allowed()}")
    # Doubles also take integer literals from YAML (``rate_hz: 1200``): dynamic typing lets
    # them through and from_flat() converts and range-checks them.
    d.dynamic_typing = elem is float
    if typing.get_origin(info.type) is not list and info.low is not None \
            and info.high is not None:
        if elem is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(info.low),
                                                         to_value=float(info.high))]
        elif elem is int:
            d.integer_range = [IntegerRange(from_value=int(info.low), to_value=int(info.high))]
    return d


def declare_config(node: Node, cls: type, prefix: str = "") -> Any:
    """Declare every field of ``cls`` as a read-only parameter and return the validated config.

    Raises :class:`ConfigError` naming the parameter and its allowed range or type.
    """
    values = {}
    for info in flatten(cls):
        name = prefix + info.name
        descriptor = _descriptor(info)
        # rclpy types an empty list as a byte array whatever the descriptor says: declare
        # empty-list parameters by type instead (unset unless overridden; default used then).
        initial = info.value
        if isinstance(info.value, list) and not info.value:
            initial = Parameter.Type(descriptor.type)
            descriptor.dynamic_typing = False  # rclpy forbids it with a declared type
        try:
            node.declare_parameter(name, initial, descriptor)
        except InvalidParameterTypeException as exc:
            raise ConfigError(name, _override(node, name), _type_text(info)) from exc
        except InvalidParameterValueException as exc:
            raise ConfigError(name, _override(node, name), info.allowed()) from exc
        except ParameterException as exc:
            raise ConfigError(name, None, f"{info.allowed()} ({exc})") from exc
        try:
            value = node.get_parameter(name).value
        except ParameterUninitializedException:
            value = None
        # An empty YAML list ``[]`` carries no type: ROS leaves the parameter unset (None).
        values[info.name] = info.value if value is None else value
    try:
        return from_flat(cls, values)
    except ConfigError as exc:
        raise ConfigError(prefix + exc.name, exc.value, exc.allowed) from exc


def _override(node: Node, name: str) -> Any:
    override = node._parameter_overrides.get(name)  # noqa: SLF001  (for the error message only)
    return None if override is None else override.value


def _type_text(info: ParamInfo) -> str:
    if typing.get_origin(info.type) is list:
        (elem,) = typing.get_args(info.type)
        return f"a list of {elem.__name__} values {info.allowed()}"
    return f"a {info.type.__name__} {info.allowed()}"


def _wildcard_only_keys(node: Node, argv: list[str]) -> set[str]:
    """Parameter names that the process's params files give only in wildcard sections (a
    section name with ``*``), not in one naming this node, nor as ``-p``."""
    files, given = [], set()
    args = iter(argv[argv.index("--ros-args") + 1:] if "--ros-args" in argv else [])
    for arg in args:
        if arg == "--params-file":
            files.append(next(args, ""))
        elif arg in ("-p", "--param"):
            given.add(next(args, "").partition(":=")[0])
    shared, own = set(), set()
    names = {node.get_name(), node.get_fully_qualified_name(),
             node.get_fully_qualified_name().lstrip("/")}
    for path in files:
        try:
            doc = yaml.safe_load(Path(path).read_text()) or {}
        except (OSError, yaml.YAMLError):
            continue  # rcl has read it already, or refused it
        for section, body in doc.items():
            keys = flatten_params(((body or {}).get("ros__parameters")) or {}) \
                if isinstance(body, dict) else {}
            if is_wildcard_section(section):
                shared.update(keys)
            elif str(section) in names:
                own.update(keys)
    return shared - own - given


QOS_OVERRIDES = "qos_overrides."  # rclpy's QoS override parameters (declared per subscription)
# every node's process scheduling (tactile_servo.ros.realtime), declared by node_main once the
# node exists: a node's own check in its constructor comes before
PROCESS_PARAMETERS = "realtime."
_OVERRIDABLE = QoSOverridingOptions([QoSPolicyKind.HISTORY, QoSPolicyKind.DEPTH,
                                     QoSPolicyKind.RELIABILITY, QoSPolicyKind.DURABILITY])


def reject_unknown_parameters(node: Node, qos_declared: bool = False,
                              argv: list[str] | None = None) -> None:
    """Raise ConfigError for a parameter given on the command line or in a params file that the
    node never declared (ROS would silently ignore the typo). A key that only a wildcard section
    (``/**:``) gives is meant for whichever nodes declare it: ignored here, with a warning.
    ``qos_declared``: the node has made its subscriptions, so ``qos_overrides.*`` are checked
    too, and ``realtime.*`` (before, neither is declared yet). ``argv``: the process's (``sys.argv``)."""
    declared = set(node._parameters)  # noqa: SLF001
    unknown = sorted(n for n in set(node._parameter_overrides) - declared  # noqa: SLF001
                     if qos_declared or not n.startswith((QOS_OVERRIDES, PROCESS_PARAMETERS)))
    shared = _wildcard_only_keys(node, sys.argv if argv is None else argv)
    for name in [n for n in unknown if n in shared]:
        unknown.remove(name)
        node.get_logger().warning(f"parameter '{name}' of a '/**' section: not a parameter of "
                                  f"this node, ignored")
    if unknown:
        raise ConfigError(unknown[0], _override(node, unknown[0]),
                          f"a parameter of node '{node.get_name()}' (unknown parameter; "
                          f"{len(unknown)} unknown in all: {', '.join(unknown[:5])})")


def subscribe(node: Node, msg_type: type, topic: str, callback: Callable, qos: QoSProfile,
              on_matched: Callable[[], None] | None = None, **kwargs):
    """``create_subscription`` whose QoS (history, depth, reliability, durability) a user can
    override: ``qos_overrides./<topic>.subscription.reliability: best_effort`` connects a
    best-effort driver; ``qos`` stays the default (reliable, for lockstep and recording).
    ``on_matched()`` runs whenever the subscription is matched with a publisher or loses one
    (the node's status says so at once:
    :meth:`~tactile_servo.ros.node_status.NodeStatus.matched`)."""
    if on_matched is not None:
        kwargs["event_callbacks"] = SubscriptionEventCallbacks(matched=lambda _: on_matched())
    try:
        return node.create_subscription(msg_type, topic, callback, qos,
                                        qos_overriding_options=_OVERRIDABLE, **kwargs)
    except (InvalidParameterTypeException, InvalidParameterValueException, ParameterException,
            RuntimeError, ValueError, KeyError) as exc:  # rclpy: RuntimeError on a bad policy
        name = f"{QOS_OVERRIDES}{node.resolve_topic_name(topic)}.subscription"
        raise ConfigError(name, None, f"history keep_last/keep_all, depth >= 0, reliability "
                                      f"reliable/best_effort, durability volatile/"
                                      f"transient_local ({exc})") from exc


def accept_live_parameters(node: Node, cls: type, current: Callable[[], Any],
                           apply: Callable[[Any], None], prefix: str = "") -> None:
    """Let ``set_parameters`` change the live parameters of config ``cls`` (the others are
    declared read-only, so ROS refuses them). A change is validated as at start-up (ranges,
    the config's own checks, with every other value as it is now); a refused one keeps the old
    values and says why. ``apply`` gets the new config: it takes effect at the next step."""

    def on_set(parameters: list[Parameter]) -> SetParametersResult:
        names = {prefix + i.name: i.name for i in flatten(cls)}
        mine = [p for p in parameters if p.name in names]
        if not mine:
            return SetParametersResult(successful=True)
        values = {i.name: i.value for i in flatten(current())}
        for p in mine:
            values[names[p.name]] = p.value
        try:
            new = from_flat(cls, values)
        except ConfigError as exc:
            node.get_logger().warning(f"refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc.with_prefix(prefix)))
        apply(new)
        node.get_logger().info("set " + ", ".join(f"{p.name} = {p.value!r}" for p in mine))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
