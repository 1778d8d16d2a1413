"""The entry-point idiom shared by the nodes (ros2/demos style, EventsExecutor-safe)."""
from __future__ import annotations

import gc
import os
import signal
import sys
import time
from typing import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from threadpoolctl import threadpool_limits

from tactile_servo.core.config import ConfigError
from tactile_servo.ros.bag import DRAIN_LIMIT_S
from tactile_servo.ros.params import declare_config, reject_unknown_parameters
from tactile_servo.ros.realtime import (PREFIX as REALTIME, RealtimeConfig, apply_realtime,
                                        freeze_garbage, given_parameters, process_config,
                                        realtime_config_of)

__all__ = ["spin_node", "spin_nodes", "spin_until_shutdown", "drain", "schedule_process",
           "BLAS_THREAD_VARIABLES", "limit_blas_threads"]

# where a user sets BLAS's threads; any of them set: the user's choice stands
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def limit_blas_threads() -> bool:
    """BLAS on one thread in a node process, unless the environment says otherwise.

    A node's linear algebra is small (a 7-joint IK step, the DDMPC's QP data): OpenBLAS's
    worker threads cannot speed it up, and where a call is large enough to start them they spin
    afterwards, taking the core the other node processes need. Measured here (2 cores): a
    JointState publish right after three 120 x 120 solves took 288 us of wall time with
    OpenBLAS's default threads, 73 us with one (its CPU time 71-86 us either way). In the graph
    itself the limit changed nothing measurable (``bench hops`` variant ``blas-threads``): the
    nodes' matrices stay below OpenBLAS's threading threshold. Returns whether the limit was
    applied."""
    if any(os.environ.get(v) for v in BLAS_THREAD_VARIABLES):
        return False
    threadpool_limits(limits=1, user_api="blas")
    # libraries loaded later (scipy's own OpenBLAS) read these when they load
    for variable in BLAS_THREAD_VARIABLES[:2]:
        os.environ[variable] = "1"
    return True


def spin_until_shutdown(node: Node, executor) -> None:
    """The default loop: serve callbacks until the context shuts down."""
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.1)


class _StopOnSignal:
    """SIGINT/SIGTERM end the loop instead of the context, so that what is already queued can
    still be served (the recorder's last messages) before the nodes close."""

    def __init__(self):
        self.stop = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handle)

    def _handle(self, *_):
        self.stop = True

    def loop(self, node: Node, executor) -> None:
        while rclpy.ok() and not self.stop:
            executor.spin_once(timeout_sec=0.1)


def _executor_for(nodes: list[Node]):
    """The EventsExecutor, unless a node needs the single-threaded one (a node says so with
    its ``executor_class()``: the recorder, for message info, which the Jazzy EventsExecutor
    cannot pass); one executor serves every node of the process."""
    wanted = {getattr(n, "executor_class", lambda: EventsExecutor)() for n in nodes}
    return (SingleThreadedExecutor if SingleThreadedExecutor in wanted else EventsExecutor)()


def drain(executor, nodes: Sequence[Node], quiet_s: float) -> None:
    """Serve what is still queued until the nodes have handled nothing new for ``quiet_s``
    (a node says what it handled with ``messages_handled()``; without it: for ``quiet_s``),
    at most :data:`DRAIN_LIMIT_S`: a recorder behind its topics writes its backlog whole."""
    def handled() -> int:
        return sum(n.messages_handled() for n in nodes if hasattr(n, "messages_handled"))

    now = time.monotonic()
    limit, quiet_until, seen = now + DRAIN_LIMIT_S, now + quiet_s, handled()
    while rclpy.ok() and time.monotonic() < min(quiet_until, limit):
        executor.spin_once(timeout_sec=0.01)
        if (count := handled()) != seen:
            seen, quiet_until = count, time.monotonic() + quiet_s


def spin_node(factory: Callable[[], Node], name: str, args=None,
              loop: Callable[[Node, object], None] = spin_until_shutdown,
              drain_on_stop_s: float = 0.0) -> int:
    """Create the node, run ``loop(node, executor)`` (default: spin until shutdown), clean up.

    EventsExecutor: ``spin_once(0)`` costs ~0.1 ms here against ~0.4 ms for the
    SingleThreadedExecutor (shared ros-wheels notes); its ``spin()`` never returns, so loops
    call ``spin_once`` with a timeout. Exit codes: 0 clean, 2 invalid parameters (the message
    names the parameter and its allowed range), 3 timed out waiting for the graph.
    ``drain_on_stop_s`` > 0: SIGINT/SIGTERM stop the spinning, then queued callbacks are served
    until none came for that long (:func:`drain`) before the node closes (the default loop
    only).
    """
    if drain_on_stop_s > 0.0:
        stopper = _StopOnSignal()
        return spin_nodes([factory], name, args, stopper.loop, drain_s=drain_on_stop_s,
                          own_signals=True)
    return spin_nodes([factory], name, args, loop)


def schedule_process(name: str, node_names: Sequence[str], argv: list[str]) -> RealtimeConfig:
    """The process's ``realtime.*`` settings, read from the command line before any node
    exists and applied, so the middleware's threads (started with the first node) inherit
    them; what the system refuses is said in one line each, and the node runs on."""
    cfg = process_config([realtime_config_of(given_parameters(argv, n)) for n in node_names])
    for refusal in apply_realtime(cfg):
        print(f"[WARN] [{name}]: {refusal}", file=sys.stderr, flush=True)
    return cfg


def spin_nodes(factories: Sequence[Callable[[], Node]], name: str, args=None,
               loop: Callable[[Node, object], None] = spin_until_shutdown, main: int = 0,
               drain_s: float = 0.0, own_signals: bool = False,
               prepare: Callable[[list[Node]], object] | None = None,
               node_names: Sequence[str] | None = None) -> int:
    """:func:`spin_node` for several nodes in one process and one executor (composition):
    ``loop`` runs on ``factories[main]``'s node and serves every node's callbacks; when it
    returns, the executor serves what is still queued until nothing came for ``drain_s`` (the
    last messages of a finished simulation reach the recorder beside it), then every node is closed and
    destroyed, last first. ``prepare(nodes)``, if given, runs once they all exist (the
    container's intra-process links). ``node_names``: the nodes' names (default ``[name]``),
    whose ``realtime.*`` parameters schedule the process (:func:`schedule_process`)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO if own_signals
               else None)
    nodes: list[Node] = []
    code = 0
    started = False
    try:
        scheduled = schedule_process(name, node_names or [name],
                                     list(sys.argv if args is None else args))
        for factory in factories:
            nodes.append(factory())
            # declared here, for every node alike: read above, before the node existed
            declared = declare_config(nodes[-1], RealtimeConfig, REALTIME)
            if declared != scheduled and len(factories) == 1:  # e.g. a remapped node name
                for refusal in apply_realtime(declared):
                    nodes[-1].get_logger().warning(refusal)
            reject_unknown_parameters(nodes[-1], qos_declared=True)
        started = True
        limit_blas_threads()  # after the nodes' imports loaded their libraries
        if prepare is not None:
            prepare(nodes)
        freeze_garbage(scheduled)
        executor = _executor_for(nodes)
        for node in nodes:
            executor.add_node(node)
        loop(nodes[main], executor)
        drain(executor, nodes, drain_s)
    except ValueError as exc:
        # at start-up: ConfigError and the cores' checks of their configuration; later only a
        # ConfigError is a parameter's fault (e.g. clock.start_when_subscribed), anything else
        # raised while spinning is a bug and is reported as one
        if started and not isinstance(exc, ConfigError):
            raise
        print(f"{name}: invalid parameter: {exc}", file=sys.stderr)
        code = 2
    except TimeoutError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        code = 3
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # SIGINT shuts the context down from rclpy's signal handler, possibly between a loop's
        # rclpy.ok() check and its next publish, which then raises "context is invalid": that
        # is the requested clean stop, anything else is a real error
        if rclpy.ok():
            raise
    finally:
        gc.unfreeze()  # what the loop froze may go once the nodes do
        for node in reversed(nodes):
            close = getattr(node, "close", None)
            if close:
                close()
            node.destroy_node()
        try:
            rclpy.try_shutdown()
        except _rclpy.RCLError:
            # "rcl_shutdown already called": SIGINT's handler shut the context down between
            # try_shutdown's check and its call (seen once in CI); the stop that was asked for
            if rclpy.ok():
                raise
    return code
