"""Real-time scheduling of a node process: policy and priority, CPU affinity, locked memory.

What ros2_control's ``ros2_control_node`` (``thread_priority``, ``cpu_affinity``,
``lock_memory``) and MoveIt Servo (``thread_priority``) offer, as the ``realtime.*`` parameters
every node of this package declares (:class:`RealtimeConfig`). :mod:`tactile_servo.ros.node_main`
reads them from the command line (:func:`given_parameters`) and applies them
(:func:`apply_realtime`) after ``rclpy.init`` and before the first node exists, so that the
middleware's threads, started with the first node, inherit them; the threads already running
(BLAS's, the ROS wheels' logging) are set one by one.

Where the system refuses (no ``CAP_SYS_NICE`` and no ``rtprio`` limit, no ``CAP_IPC_LOCK`` and
a small ``memlock`` limit, a CPU not in the process's set), :func:`apply_realtime` returns one
line per refusal and the node runs on at what it has: docs/realtime.md says how to grant them
on a normal Linux and in a container. No rclpy import: the runner reads profiles with it too.
"""
from __future__ import annotations

import ctypes
import gc
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from tactile_servo.core.config import ConfigError, flatten_params, from_flat, param

__all__ = ["RealtimeConfig", "PREFIX", "POLICIES", "given_parameters", "realtime_config_of",
           "process_config", "apply_realtime", "freeze_garbage", "thread_ids"]

PREFIX = "realtime."  # the parameters' names in every node
POLICIES = {"other": os.SCHED_OTHER, "fifo": os.SCHED_FIFO, "rr": os.SCHED_RR}
_MCL_CURRENT, _MCL_FUTURE = 1, 2  # <sys/mman.h>


@dataclass
class RealtimeConfig:
    """How the node's process is scheduled (``realtime.*``; read once, at start-up)."""

    policy: str = param("other", "scheduling policy of every thread of the node's process: "
                        "other (time sharing, the default), fifo or rr (real time: runs before "
                        "every 'other' thread; needs CAP_SYS_NICE or an rtprio limit)",
                        choices=tuple(POLICIES))
    priority: int = param(0, "real-time priority with fifo or rr (1 lowest, 99 highest; "
                          "ros2_control's loop uses 50); 0 with other", low=0, high=99,
                          integer=True)
    cpu_affinity: list[int] = param([], "the CPUs the process may run on (empty: every CPU "
                                    "it was given)", low=0, high=4095, integer=True)
    lock_memory: bool = param(False, "lock the process's memory in RAM (mlockall current and "
                              "future pages): no page fault waits for the disk; needs "
                              "CAP_IPC_LOCK or a memlock limit above the process's size")
    freeze_gc: bool = param(True, "once the nodes exist, move every object made so far out of "
                            "the garbage collector's reach (gc.freeze): its full collections "
                            "then scan only what the loop allocates")

    def check(self) -> None:
        if (self.policy == "other") != (self.priority == 0):
            raise ConfigError("priority", self.priority,
                              "0 with policy 'other', 1..99 with 'fifo' or 'rr'")

    @property
    def realtime(self) -> bool:
        return self.policy != "other"


def _sections_for(doc: dict, node: str) -> list[dict]:
    """A params file's sections that apply to node ``node``: the wildcard one first (``/**``),
    then its own (``node``, ``/node``, ``/**/node``), as rcl merges them."""
    shared, own = [], []
    for section, body in (doc or {}).items():
        if not isinstance(body, dict) or not isinstance(body.get("ros__parameters"), dict):
            continue
        key = str(section).lstrip("/")
        if key == "**":
            shared.append(body["ros__parameters"])
        elif key in (node, f"**/{node}"):
            own.append(body["ros__parameters"])
    return shared + own


def given_parameters(argv: list[str], node: str) -> dict[str, Any]:
    """The parameter values the command line gives node ``node`` (``--ros-args
    --params-file F`` sections ``/**`` and the node's, then ``-p name:=value``, later ones
    winning), read before the node exists; dotted names."""
    values: dict[str, Any] = {}
    args = iter(argv[argv.index("--ros-args") + 1:] if "--ros-args" in argv else [])
    for arg in args:
        if arg == "--params-file":
            path = next(args, "")
            try:
                doc = yaml.safe_load(Path(path).read_text())
            except (OSError, yaml.YAMLError):
                continue  # rcl has refused it already, with its own message
            for body in _sections_for(doc if isinstance(doc, dict) else {}, node):
                values.update(flatten_params(body))
        elif arg in ("-p", "--param"):
            name, _, text = next(args, "").partition(":=")
            target, _, short = name.rpartition(":")
            if target in ("", node):
                values[short] = yaml.safe_load(text) if text else None
    return values


def realtime_config_of(values: dict[str, Any]) -> RealtimeConfig:
    """The ``realtime.*`` entries of a node's parameter values, validated (ConfigError names
    the parameter)."""
    mine = {k[len(PREFIX):]: v for k, v in values.items() if k.startswith(PREFIX)}
    try:
        return from_flat(RealtimeConfig, mine)
    except ConfigError as exc:
        raise exc.with_prefix(PREFIX) from None


def process_config(configs: list[RealtimeConfig]) -> RealtimeConfig:
    """One process, several nodes (a container): the most urgent node's settings (highest
    priority, real time first), memory locked if any node asks, the union of their CPUs."""
    top = max(configs, key=lambda c: (c.realtime, c.priority))
    cpus = sorted({c for cfg in configs for c in cfg.cpu_affinity}) \
        if all(cfg.cpu_affinity for cfg in configs) else []
    return RealtimeConfig(top.policy, top.priority, cpus, any(c.lock_memory for c in configs),
                          all(c.freeze_gc for c in configs))


def thread_ids() -> list[int]:
    """The ids of this process's threads (Linux: /proc/self/task)."""
    return [int(t) for t in os.listdir("/proc/self/task")]


def _for_every_thread(call) -> OSError | None:
    """``call(tid)`` on each thread of the process; the first refusal (the rest are alike)."""
    for tid in thread_ids():
        try:
            call(tid)
        except ProcessLookupError:
            continue  # ended meanwhile
        except OSError as exc:
            return exc
    return None


def apply_realtime(cfg: RealtimeConfig) -> list[str]:
    """Apply ``cfg`` to every thread of this process (threads started afterwards inherit it);
    one line per setting the system refused (the process keeps what it had for that one)."""
    refused: list[str] = []
    if cfg.cpu_affinity:
        allowed = os.sched_getaffinity(0)
        cpus = set(cfg.cpu_affinity) & allowed
        if not cpus:
            refused.append(f"{PREFIX}cpu_affinity {cfg.cpu_affinity}: none of the CPUs "
                           f"{sorted(allowed)} this process may use; running on those")
        else:
            if cpus != set(cfg.cpu_affinity):
                refused.append(f"{PREFIX}cpu_affinity: CPUs {sorted(set(cfg.cpu_affinity) - cpus)}"
                               f" not available; running on {sorted(cpus)}")
            exc = _for_every_thread(lambda tid: os.sched_setaffinity(tid, cpus))
            if exc:
                refused.append(f"{PREFIX}cpu_affinity {sorted(cpus)} refused "
                               f"({exc.strerror}); running on {sorted(allowed)}")
    if cfg.lock_memory:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) != 0:
            err = ctypes.get_errno()
            libc.munlockall()  # nothing half locked, no future pages either
            refused.append(f"{PREFIX}lock_memory refused ({os.strerror(err)}): memory not "
                           f"locked; needs CAP_IPC_LOCK or a larger memlock limit "
                           f"(docs/realtime.md)")
    if cfg.realtime:
        policy = POLICIES[cfg.policy]
        exc = _for_every_thread(
            lambda tid: os.sched_setscheduler(tid, policy, os.sched_param(cfg.priority)))
        if exc:
            # undo a partial success: every thread of the process at one policy
            _for_every_thread(lambda tid: os.sched_setscheduler(
                tid, os.SCHED_OTHER, os.sched_param(0)))
            refused.append(f"{PREFIX}policy {cfg.policy} priority {cfg.priority} refused "
                           f"({exc.strerror}): running at normal priority; needs "
                           f"CAP_SYS_NICE or an rtprio limit >= {cfg.priority} "
                           f"(docs/realtime.md)")
    return refused


def freeze_garbage(cfg: RealtimeConfig) -> bool:
    """With ``cfg.freeze_gc``: collect once, then freeze what exists (the nodes, their
    libraries' objects), so the collector's later passes scan only the loop's own allocations.
    Returns whether it froze."""
    if not cfg.freeze_gc:
        return False
    gc.collect()
    gc.freeze()
    return True
