"""What every simulator node shares (ROS side): the clock, the lockstep handshake, joint commands.

A simulator node wraps one :class:`sim_bridge.world.SimWorld`. :class:`SimNode` owns

* the **clock** (``clock.*``): ``lockstep`` steps as fast as allowed (optionally bounded), so
  results do not depend on machine load; ``realtime`` paces by the wall clock and counts
  overruns; ``/clock`` is published after every frame;
* the **start-up gate** (``clock.start_when_subscribed``): sim time stays at 0 until the listed
  topics have subscribers (and, with the handshake, ``joint_commands`` a publisher); with
  ``clock.start_when_recorded_by``, also until the recorder reads every advertised topic;
* the **lockstep handshake** (``clock.wait_for_command``): after each frame, wait for the joint
  command stamped at or after it, so the loop closes frame by frame at any machine speed;
* **joint commands** (``joint_commands``, sensor_msgs/JointState by name, partial allowed):
  NaN/inf, unknown or repeated names, mismatched lengths and positions beyond the limits are
  rejected naming the field; the last valid command holds;
* **reset** (``~/reset``, std_srvs/Trigger): the world back to its start (joints, objects,
  pending commands) before the next frame, while sim time and the run go on.

Real time is paced per physics step: each step runs when the wall clock reaches its start,
commands are taken as they arrive (and act from the next physics step on, as on a real arm),
and a frame is published when its scan ends.

It also measures the loop (:class:`LoopTiming`), in both clock modes: for every frame, the
end-to-end latency from the sample time the answering command carries (the features' row sample
time, passed on by controller and IK) to that command's arrival here, deadlines missed (no
answer before the next frame is published, one scan period later) and frames late (real time:
a frame published more than one period after its scan ended). They go to ``/diagnostics`` (diagnostic_msgs/
DiagnosticArray, once per wall second and at the end) and into the final log line.

A world's node subclasses it, creates its publishers, and implements :meth:`SimNode.publish_frame`
(what one frame's result becomes on the wire).
"""
from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from sim_bridge.world import SimWorld
from tactile_servo.core.commands import JointCommandInput, JointLimits
from tactile_servo.core.config import ConfigError, param
from tactile_servo.core.errors import Rejection
from tactile_servo.core.timing import DurationWindow
from tactile_servo.ros import topics
from tactile_servo.ros.codecs import OK, WARN, from_time, status_array, to_time
from tactile_servo.ros.node_status import subscription_matches
from tactile_servo.ros.params import declare_config, reject_unknown_parameters, subscribe
from tactile_servo.ros.services import offer_trigger
from tactile_servo.ros.qos import reliable
from tactile_servo.ros.reject_log import RejectLog

__all__ = ["ClockConfig", "SimNode", "LoopTiming", "run_sim_node"]


@dataclass
class ClockConfig:
    mode: str = param("lockstep", "lockstep: as fast as allowed, deterministic; realtime: paced "
                      "by the wall clock", choices=("lockstep", "realtime"))
    max_realtime_factor: float = param(
        0.0, "lockstep only: upper bound on sim time / wall time (0 = unbounded)", low=0.0,
        high=1000.0)
    duration_s: float = param(0.0, "stop after this much sim time (0 = run until shut down)",
                              unit="s", low=0.0)
    wait_for_command: bool = param(
        False, "lockstep only: after each frame, wait for a joint command stamped at or after "
        "it (the controller graph's answer), so the loop closes the same way at any speed")
    command_timeout_s: float = param(2.0, "wall time to wait for that command before going on "
                                     "(counted and logged)", unit="s", low=0.001, high=600.0)
    start_when_subscribed: list[str] = param(
        [], "hold sim time at 0 until each of these published topics has a subscriber, or "
        "'topic:N' N of them (a graph that records from the first frame)")
    start_when_connected: list[str] = param(
        [], "also hold it until each of these topics of other nodes ('topic' or 'topic:N') has "
        "a publisher and a subscriber, or N of them: the controller chain is up (what the "
        "runner waits for before it starts the simulator; a launch file starts all at once)")
    start_when_recorded_by: str = param(
        "", "also hold sim time at 0 until this node (the recorder) subscribes to every topic "
        "the graph advertises but those of not_recorded ('' = no such wait): a graph started "
        "all at once, by a launch file, records every topic from its first message")
    not_recorded: list[str] = param(
        ["/rosout", "/parameter_events"], "topics start_when_recorded_by does not wait for "
        "(the recorder's exclude)")
    start_timeout_s: float = param(30.0, "give up waiting for those subscribers after this long",
                                   unit="s", low=0.0)
    start_settle_s: float = param(
        0.5, "wall time to wait after they matched (the reader may match the writer later than "
        "the writer matches the reader)", unit="s", low=0.0, high=10.0)


class LoopTiming:
    """Per-frame timing of the closed loop as the simulator sees it (wall clock).

    Frame k **misses its deadline** when no joint command stamped at or after its stamp has
    arrived by the time frame k + 1 is published. Its **answer latency** (publication to the
    answering command's arrival) is kept all the same, late answers included, so that the
    percentiles describe every answered frame and not only the punctual ones. A miss is put
    down to one of two causes: the answer took longer than the nominal frame period
    (``missed_slow_answer``: the chain's fault), or it did not, and frame k + 1 came early
    because frame k was published late (``missed_early_next``: the simulator's pacing; its
    own lag behind the schedule is ``publish_lag_*``); ``missed_unanswered``: no answer yet.

    Counts are over the whole run; the percentiles over the last ``window`` frames (60 s at
    250 Hz by default), so that memory and the once-a-second summary stay bounded however long
    the run (an hour's soak: ``tactile-servo bench soak``).
    """

    WINDOW = 15000  # frames the percentiles cover
    PENDING = 64  # unanswered frames kept waiting for a late answer (then given up)

    def __init__(self, window: int = WINDOW, period_s: float = math.inf):
        self.period_s = period_s  # nominal frame period (a miss's cause)
        self.e2e = DurationWindow(window)  # per answered frame, the newest
        self.answer = DurationWindow(window)  # publication to answer arrival
        self.publish_lag = DurationWindow(window)  # behind the schedule
        self.answered = 0
        self.first_wall: float | None = None
        self.last_wall = 0.0
        self.frames = 0
        self.missed_deadlines = 0
        self.missed_slow_answer = 0
        self.late_answers = 0
        self.unanswered = 0  # given up (more than PENDING frames behind)
        self.late_frames = 0
        # frames not answered yet, oldest first: [stamp, publish wall, end sim, missed]
        self._pending: deque[list] = deque()

    def published(self, stamp_s: float, frame_end_s: float, lag_s: float | None = None) -> None:
        """A frame scanned from ``stamp_s`` to ``frame_end_s`` (sim time) was published now,
        ``lag_s`` behind its schedule (real time)."""
        self.frames += 1
        now = time.perf_counter()
        self.first_wall = now if self.first_wall is None else self.first_wall
        self.last_wall = now
        if lag_s is not None:
            self.publish_lag.add(lag_s)
        if len(self._pending) >= self.PENDING:
            self._pending.popleft()
            self.unanswered += 1
        self._pending.append([stamp_s, now, frame_end_s, False])

    def command(self, stamp_s: float) -> None:
        """A joint command stamped ``stamp_s`` arrived now: it answers every waiting frame
        whose stamp it reaches."""
        now = time.perf_counter()
        while self._pending and stamp_s >= self._pending[0][0] - 1e-9:
            _, published, end, missed = self._pending.popleft()
            answer = now - published
            self.answer.add(answer)
            self.e2e.add(answer + (end - stamp_s))
            if missed:
                self.late_answers += 1
                if answer > self.period_s:
                    self.missed_slow_answer += 1
            else:
                self.answered += 1

    def next_frame(self) -> None:
        """The next frame is about to be published: a waiting frame missed its deadline."""
        for frame in self._pending:
            if not frame[3]:
                frame[3] = True
                self.missed_deadlines += 1

    def summary(self) -> dict[str, float]:
        out = {"frames": self.frames, "answered_frames": self.answered,
               "latency_window_frames": len(self.e2e),
               "missed_deadlines": self.missed_deadlines, "late_answers": self.late_answers,
               "missed_slow_answer": self.missed_slow_answer,
               "missed_early_next": self.late_answers - self.missed_slow_answer,
               # not answered (yet) when the summary is taken, or given up
               "missed_unanswered": self.missed_deadlines - self.late_answers,
               "unanswered_frames": self.unanswered, "late_frames": self.late_frames,
               "loop_wall_s": (self.last_wall - self.first_wall) if self.first_wall else 0.0}
        for name, window in (("e2e", self.e2e), ("answer", self.answer),
                             ("publish_lag", self.publish_lag)):
            out.update(window.summary(name))
        # the end-to-end latency's spread, for the lockstep command delay (sim_bridge.
        # command_delay: its median and 99th percentile)
        spread = (1, 10, 25, 75, 90)
        for q, value in zip(spread, self.e2e.percentiles_ms(spread)):
            out[f"e2e_p{q:02d}_ms"] = value
        return out


class SimNode(Node):
    """Base of the simulator nodes; ``params`` must have a ``clock`` (:class:`ClockConfig`)."""

    def __init__(self, node_name: str, params_type: type, **kwargs):
        super().__init__(node_name, **kwargs)
        self.params = declare_config(self, params_type)
        reject_unknown_parameters(self)
        self.rejects = RejectLog(self.get_logger())
        self.last_command_stamp = -math.inf  # of any message on joint_commands, valid or not
        self.last_frame_stamp = -math.inf
        self.command_timeouts = 0
        self.fault_events = 0
        self.resets = 0  # ~/reset calls applied
        self.reset_requested = False
        self.timing = LoopTiming()
        self.publish_lag_s: float | None = None  # real time: the frame's lag behind schedule
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, reliable())
        self.pub_diagnostics = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                                     reliable())
        wall = RosClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self.publish_diagnostics, clock=wall)

    def attach_world(self, world: SimWorld, initial_command: np.ndarray) -> None:
        """Take the world and start listening for joint commands."""
        self.world = world
        self.timing.period_s = world.frame_period_s
        self.initial_command = np.asarray(initial_command, dtype=float).copy()
        self.joint_input = JointCommandInput(
            JointLimits(tuple(world.joint_names), world.joint_lower, world.joint_upper),
            initial_command)
        sub = self.subscribe(JointState, topics.JOINT_COMMANDS, self.on_joint_command)
        self.command_topic = sub.topic_name
        offer_trigger(self, topics.RESET_SERVICE, self.request_reset,
                      lambda _: self.publish_diagnostics())

    def request_reset(self) -> str:
        """``~/reset``: the world goes back to its start before the next frame (a frame is
        never cut in two); sim time, the clock and the run go on."""
        self.reset_requested = True
        return f"the world goes back to its start before the frame after sim time " \
               f"{self.world.time_s:.3f} s"

    def _reset_world(self) -> None:
        self.reset_requested = False
        self.world.reset_to_start()
        self.joint_input.positions = self.initial_command.copy()
        self.resets += 1
        self.get_logger().warning(f"world reset to its start at sim time "
                                  f"{self.world.time_s:.3f} s ({self.resets} resets)")

    def subscribe(self, msg_type: type, topic: str, callback):
        """A reliable subscription; its matching a publisher is reported on /diagnostics at
        once (the loop status's ``publishers.<topic>``)."""
        return subscribe(self, msg_type, topic, callback, reliable(),
                         on_matched=self.publish_diagnostics)

    def reject(self, topic: str, rejection: Rejection) -> None:
        self.rejects.reject(topic, rejection)

    def on_joint_command(self, msg: JointState) -> None:
        stamp = from_time(msg.header.stamp)
        self.timing.command(stamp)
        self.last_command_stamp = max(self.last_command_stamp, stamp)
        answer = self.joint_input.accept(msg.name, msg.position)
        if answer.rejected is not None:
            self.reject(topics.JOINT_COMMANDS, answer.rejected)
            return
        # the lockstep command delay stands in for the chain's latency: in real time the chain
        # has its own, so the command acts on arrival
        lockstep = self.params.clock.mode == "lockstep"
        self.world.set_joint_command(answer.positions, stamp if lockstep else None)

    # -- one frame --------------------------------------------------------------------------------
    def publish_frame(self, result) -> float | None:
        """Publish one frame's result; returns the stamp a joint command must reach to answer it
        (the sensor frame's stamp), None when no sensor frame went out (a skin pause)."""
        raise NotImplementedError

    def step_and_publish(self, before_step=None, before_publish=None) -> None:
        """One frame: physics and scan (``before_step(t)`` before each physics step), then
        ``before_publish()``, then its messages."""
        if self.reset_requested:
            self._reset_world()
        result = self.world.step_frame(before_step)
        if before_publish is not None:
            before_publish()
        self.timing.next_frame()
        self.pub_clock.publish(Clock(clock=to_time(self.world.time_s)))
        stamp = self.publish_frame(result)
        if stamp is not None:  # else nothing to answer: the handshake does not wait
            self.last_frame_stamp = stamp
            self.timing.published(stamp, self.world.time_s, self.publish_lag_s)
        for event in getattr(result, "events", ()):
            self.publish_fault(event)

    def publish_fault(self, event) -> None:
        """An injected fault started or ended (sim_bridge.faults): on /diagnostics at once, so
        the bag shows it at its sim time, and in the log."""
        self.fault_events += 1
        active = sorted(self.world.faults.active)
        self.get_logger().warning(f"fault injected: {event.describe()}"
                                  + (f" (active: {', '.join(active)})" if active else ""))
        name = self.get_name()
        self.pub_diagnostics.publish(status_array(
            to_time(event.time_s), name + topics.FAULTS_SUFFIX, name, WARN if active else OK,
            event.describe(), {"kind": event.kind, "edge": event.edge,
                               "time_s": f"{event.time_s:.6f}", "active": ",".join(active),
                               "events": self.fault_events}))

    def publish_diagnostics(self, final: bool = False) -> None:
        """The simulator's state and loop timing on /diagnostics (cumulative since start;
        ``final``: the last one, after the loop has ended)."""
        values = {**self.timing.summary(), "sim_time_s": self.world.time_s, "final": final,
                  "clock_mode": self.params.clock.mode, "command_timeouts": self.command_timeouts,
                  "fault_events": self.fault_events, "resets": self.resets,
                  **self.rejects.counts()}
        values.update(subscription_matches(self))
        late = self.timing.missed_deadlines or self.timing.late_frames or self.command_timeouts
        name = self.get_name()
        self.pub_diagnostics.publish(status_array(
            to_time(self.world.time_s), name + topics.LOOP_SUFFIX, name, WARN if late else OK,
            "deadlines missed or frames late" if late else "on time", values))

    def finished(self) -> bool:
        duration = self.params.clock.duration_s
        return duration > 0.0 and self.world.time_s >= duration - 1e-9

    def close(self) -> None:
        self.world.close()

    def gated_publishers(self) -> dict:
        """topic (without leading '/') -> publisher, for ``clock.start_when_subscribed``."""
        return {p.topic_name.lstrip("/"): p for p in self.publishers}


def wait_for_command(node: SimNode, executor) -> None:
    """Lockstep handshake: serve callbacks until a command answers the last frame."""
    timeout = node.params.clock.command_timeout_s
    deadline = time.monotonic() + timeout
    # a command stamped within the frame (features carry the rows' sample time) answers it
    while rclpy.ok() and node.last_command_stamp < node.last_frame_stamp - 1e-9:
        if time.monotonic() > deadline:
            node.command_timeouts += 1
            node.get_logger().warning(
                f"no joint command for the frame at {node.last_frame_stamp:.4f} s within "
                f"{timeout:g} s ({node.command_timeouts} timeouts): going on",
                throttle_duration_sec=1.0)
            return
        executor.spin_once(timeout_sec=0.01)


def wait_for_subscribers(node: SimNode, executor) -> None:
    """Hold the simulation until the topics in ``clock.start_when_subscribed`` have readers
    (and, with ``clock.wait_for_command``, ``joint_commands`` has a writer)."""
    cfg = node.params.clock
    lockstep_ack = cfg.wait_for_command and cfg.mode == "lockstep"
    if not (cfg.start_when_subscribed or cfg.start_when_connected
            or cfg.start_when_recorded_by) and not lockstep_ack:
        return
    publishers = node.gated_publishers()
    wanted = []  # (topic, fewest subscribers); an entry is "topic" or "topic:count"
    for key in ("start_when_subscribed", "start_when_connected"):
        for entry in getattr(cfg, key):
            topic, _, count = entry.partition(":")
            own = key == "start_when_subscribed"
            if not topic or (count and not count.isdigit()) or (
                    own and topic.lstrip("/") not in publishers):
                raise ConfigError(f"clock.{key}", getattr(cfg, key), (
                    f"entries 'topic' or 'topic:count' for topics this node publishes "
                    f"({', '.join(sorted(publishers))})") if own else "entries 'topic' or "
                    "'topic:count'")
            wanted.append((node.resolve_topic_name(topic), int(count or 1)))
    own = {node.resolve_topic_name(t): p for t, p in publishers.items()}

    def readers(topic: str) -> int:  # of this node's own writer: matched ones (QoS agrees)
        return own[topic].get_subscription_count() if topic in own else \
            node.count_subscribers(topic)

    deadline = time.monotonic() + cfg.start_timeout_s
    while rclpy.ok():
        unmatched = [f"{t} ({readers(t)}/{n} subscribers)" for t, n in wanted if readers(t) < n]
        unmatched += [f"{t} (no publisher)" for t, _ in wanted
                      if t not in own and node.count_publishers(t) == 0]
        if lockstep_ack and node.count_publishers(node.command_topic) == 0:
            unmatched.append(node.command_topic + " (no publisher)")
        if cfg.start_when_recorded_by:
            unmatched += [f"{t} (not recorded by {cfg.start_when_recorded_by})"
                          for t in unrecorded_topics(node, cfg.start_when_recorded_by,
                                                     cfg.not_recorded)]
        if not unmatched:
            break
        if time.monotonic() > deadline:
            raise TimeoutError(f"still waiting for {unmatched} after {cfg.start_timeout_s:g} s "
                               f"(clock.start_when_subscribed)")
        executor.spin_once(timeout_sec=0.01)
    settle_until = time.monotonic() + cfg.start_settle_s
    while rclpy.ok() and time.monotonic() < settle_until:
        executor.spin_once(timeout_sec=0.01)


def unrecorded_topics(node: SimNode, recorder: str, not_recorded: list[str]) -> list[str]:
    """Topics with a publisher other than ``recorder`` that ``recorder`` has no subscription
    to (an absent recorder records nothing: it is waited for too)."""
    out = []
    for topic, _ in node.get_topic_names_and_types():
        if topic in not_recorded:
            continue
        writers = [i for i in node.get_publishers_info_by_topic(topic) if i.node_name != recorder]
        readers = {i.node_name for i in node.get_subscriptions_info_by_topic(topic)}
        if writers and recorder not in readers:
            out.append(topic)
    return out


def run_sim_node(node: SimNode, executor) -> None:
    """The simulator's own loop: serve callbacks, step one frame, pace by the clock mode."""
    wait_for_subscribers(node, executor)
    period = node.world.frame_period_s
    cfg = node.params.clock
    pace = 1.0 if cfg.mode == "realtime" else cfg.max_realtime_factor
    handshake = cfg.mode == "lockstep" and cfg.wait_for_command
    start_wall = time.perf_counter()
    overruns = 0

    def serve_until(t_sim: float) -> None:
        """Serve callbacks (commands act as they arrive) until sim time ``t_sim`` is due."""
        due = start_wall + t_sim / pace
        while rclpy.ok() and (remaining := due - time.perf_counter()) > 0.0:
            executor.spin_once(timeout_sec=remaining)

    def publish_when_scanned() -> None:
        nonlocal start_wall, overruns
        serve_until(node.world.time_s)  # the scan ends now
        lag = time.perf_counter() - (start_wall + node.world.time_s / pace)
        if cfg.mode == "realtime":
            node.publish_lag_s = lag
            if lag > period:
                overruns += 1
                node.timing.late_frames += 1
                start_wall += lag  # do not burst to catch up; count it instead

    paced = (serve_until, publish_when_scanned) if pace > 0.0 else (None, None)
    try:
        while rclpy.ok() and not node.finished():
            executor.spin_once(timeout_sec=0.0)
            node.step_and_publish(*paced)
            if handshake:
                wait_for_command(node, executor)
    finally:  # also on Ctrl-C / SIGINT
        wall = time.perf_counter() - start_wall
        t = node.timing.summary()
        # deadlines and latencies are the wall clock's: a lockstep run has none to report
        timing = (f"; {overruns} real-time overruns, end-to-end latency p50 "
                  f"{t['e2e_p50_ms']:.2f} ms, p99 {t['e2e_p99_ms']:.2f} ms, max "
                  f"{t['e2e_max_ms']:.2f} ms; {t['missed_deadlines']} missed deadlines of "
                  f"{t['frames']} frames" if cfg.mode == "realtime" else "")
        node.get_logger().info(
            f"stopped at sim time {node.world.time_s:.3f} s after {wall:.2f} s wall "
            f"({node.world.time_s / max(wall, 1e-9):.1f}x real time), "
            f"{node.rejects.count} rejected messages, "
            f"{node.command_timeouts} command timeouts" + timing)
        if rclpy.ok():  # the final, complete figures (after the log: SIGINT may race it)
            try:
                node.publish_diagnostics(final=True)
                wait_for_acknowledgements(node)
            except Exception:
                if rclpy.ok():  # not the shutdown race: a real error
                    raise


FINAL_ACK_TIMEOUT_S = 5.0  # the longest the simulator waits for its readers at the end


def wait_for_acknowledgements(node: SimNode) -> None:
    """Until every reader has acknowledged every message of the run, at most
    :data:`FINAL_ACK_TIMEOUT_S`: a reader behind its topics (the recorder at normal priority on
    a loaded machine) would otherwise lose the last ones, the final loop status among them, when
    this process exits and its writers go."""
    deadline = time.monotonic() + FINAL_ACK_TIMEOUT_S
    for pub in node.publishers:
        remaining = deadline - time.monotonic()
        if remaining <= 0.0 or not pub.wait_for_all_acked(Duration(seconds=remaining)):
            node.get_logger().warning(
                f"not every reader acknowledged {pub.topic_name} within "
                f"{FINAL_ACK_TIMEOUT_S:g} s of the end: a slow one may miss the last messages")
            return
