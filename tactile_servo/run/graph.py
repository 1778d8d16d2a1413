"""The graph driver: an experiment file's node graph run, recorded to a bag, and scored from it.

Each node runs as its own process (the installed executables, as ``ros2 run`` starts them) with
``--params-file <experiment file>`` and the runner's overrides. In lockstep (the default) the
simulator waits, after every frame, for the joint command that answers it, so the closed loop is
the same at any machine speed; ``--realtime`` runs against the wall clock instead.

Start-up order: every node but the simulator first; once the runner sees the graph's edges
(``experiment.wait_for_edges``) it starts the simulator (``experiment.simulator``), which holds
sim time at 0 until the topics of ``experiment.start_when_subscribed`` have their readers. The
run ends when the simulator reaches the duration; every child is stopped (SIGINT, then SIGTERM,
SIGKILL), also on Ctrl-C.
Afterwards the bag is read back as ``tactile-servo analyze`` reads it (the runner records the
run's description with it): ``metrics.json``, PNG plots and ``report.html`` go to the output
folder.
"""
from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import yaml

from tactile_servo.analysis.report import analyze_bag
from tactile_servo.core.config import ConfigError
from tactile_servo.ros.bag import DRAIN_LIMIT_S, repair_bag
from tactile_servo.run.lifecycle import (Runner, RunPlan, clear_output, collected_data_sets,
                                         run_overrides)
from tactile_servo.run.realtime_profile import RealtimeProfile
from tactile_servo.run.processes import (NodeProcess, isolate_ros_environment, stop_all,
                                         wait_until)
from tactile_servo.spec.experiment import Experiment, nest_params
from tactile_servo.spec.run_description import DescriptionError, RunDescription

__all__ = ["LAYOUTS", "run_graph"]


# processes: every node its own (what ros2 run mirrors); single-process: all in one
# graph_container; chain: the controller chain (every node but the simulator and the recorder)
# in one graph_container, the simulator and the recorder each in their own process
LAYOUTS = ("processes", "single-process", "chain")


def overrides_file(overrides: dict[str, dict], path: Path) -> Path:
    """The overrides as a ROS 2 parameter file (one section per node, dotted names nested), for
    a process that runs several nodes: ``-p`` would reach all of them."""
    doc = {node: {"ros__parameters": nest_params(params)} for node, params in overrides.items()}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def run_graph(plan: RunPlan, out: str | Path, runner: Runner, sets: list[str] = (),
              realtime: bool = False, progress: bool = True, overwrite: bool = False,
              layout: str | None = None, pin_simulator: int | None = None,
              intra_process: bool = False, profile: RealtimeProfile | None = None) -> dict:
    """Run the experiment's node graph and score it from its bag. ``layout``: ``processes``
    (every node its own process, what ``ros2 run`` does), ``single-process`` (every node in one
    ``graph_container`` process with one executor) or ``chain`` (every node but the simulator
    and the recorder in one ``graph_container``). ``runner`` makes a collection run's data
    first. ``pin_simulator``: the simulator's process runs on that CPU alone and every other
    process on the other CPUs (a layout with the simulator in a process of its own).
    ``intra_process``: the containers hand messages between their nodes over directly
    (``graph_container --intra-process``; layouts ``chain`` and ``single-process``).
    ``profile``: with ``realtime``, every node's ``realtime.*`` by its role
    (:mod:`tactile_servo.run.realtime_profile`), and the layout unless one is given (then
    also the profile's intra-process delivery; an experiment with process faults keeps a
    process per node)."""
    exp = plan.experiment
    profile = profile if realtime else None
    if layout is None:
        from_profile = profile is not None and not exp.run.process_faults
        layout = profile.layout if from_profile else "processes"
        intra_process = intra_process or (from_profile and profile.intra_process)
    if layout not in LAYOUTS:
        raise ValueError(f"layout {layout!r}: one of {LAYOUTS}")
    cpus = sorted(os.sched_getaffinity(0))
    if pin_simulator is not None and (layout == "single-process" or pin_simulator not in cpus
                                      or len(cpus) < 2):
        raise ConfigError("--pin-simulator", pin_simulator, f"one of the CPUs {cpus} (two at "
                          f"least), with the simulator in a process of its own (not "
                          f"--layout single-process)")
    if intra_process and layout == "processes":
        raise ConfigError("--intra-process", True, "--layout chain or single-process (a "
                          "process per node has nothing to hand over)")
    isolate_ros_environment()
    # rclpy (the ros extra) only here: the in-process driver and the sweeps import this module
    # on machines without ROS
    from tactile_servo.ros.graph_watch import GraphWatch

    seed, duration = plan.seed, plan.duration_s
    run = exp.run
    out = Path(out)
    if run.process_faults and (layout != "processes" or not realtime):
        raise ValueError(f"{exp.path}: experiment.process_faults kill node processes while the "
                         f"clock runs on: they need --layout processes and --realtime (in "
                         f"lockstep the simulator would wait for the dead node's answers)")
    sets = list(sets) + collected_data_sets(exp, out, list(sets), runner, progress, overwrite)
    (out / "logs").mkdir(parents=True, exist_ok=True)
    bag = out / "bag"
    clear_output(out, bag, overwrite)
    scheduling = profile.overrides(exp.nodes, run.simulator, run.recorder) if profile else {}
    overrides = run_overrides(exp, seed=seed, duration_s=duration, realtime=realtime,
                              sets=sets, bag=bag, scheduling=scheduling)
    edges = {topic: (1, 1) for topic in run.wait_for_edges}  # topic -> (publishers, subscribers)
    sim = run.simulator
    procs: dict[str, NodeProcess] = {}
    description = RunDescription.of(exp, seed=seed, duration_s=duration, realtime=realtime,
                                    layout=layout, overrides=overrides)
    with GraphWatch() as watch:
        watch.publish_description(description.to_yaml())
        try:
            def container(nodes: list[str], log_name: str, *extra_args: str) -> NodeProcess:
                overrides_path = overrides_file(overrides, out / "logs" / "overrides.yaml")
                intra = ["--intra-process"] if intra_process else []
                return NodeProcess("graph_container", [*exp.files, overrides_path],
                                   extra_args=["--nodes", ",".join(nodes), *intra, *extra_args],
                                   log_path=out / "logs" / log_name)

            if layout == "single-process":
                # one process: the simulator's start-up gate waits for the others
                procs[sim] = container(exp.nodes, "graph_container.log", "--simulator", sim)
            else:
                others = [n for n in exp.nodes if n != sim]
                if layout == "chain":  # the controller chain composed, the rest on their own
                    chain = [n for n in others if n != run.recorder]
                    others = [n for n in others if n not in chain]
                    procs["chain"] = container(chain, "chain.log")
                for node in others:
                    procs[node] = NodeProcess(node, exp.files, overrides[node],
                                              log_path=out / "logs" / f"{node}.log")
                if not wait_until(lambda: _all_running(procs) or watch.spin() or all(
                        watch.connected(t, *need) for t, need in edges.items()), 60.0,
                        poll_s=0.0):
                    _fail(procs, f"controller graph did not connect: {watch.describe(edges)}")
                if run.recorder:  # the bag gets every topic from its first message on
                    wait_for_recorder(watch, exp, procs, overrides)
                procs[sim] = NodeProcess(sim, exp.files, overrides[sim],
                                         log_path=out / "logs" / f"{sim}.log")
                if pin_simulator is not None:
                    _pin(procs, sim, pin_simulator, cpus)
            watch.follow_clock(duration, progress)
            faults = ProcessFaults(exp, watch, procs, overrides, out / "logs")
            stall = _StallWatch(run.stall_timeout_s)
            while procs[sim].poll() is None:
                watch.spin(0.05 if faults.idle else 0.002)
                if stall.stalled(watch.sim_time):
                    _fail(procs, f"sim time stood at {watch.sim_time:.3f} s for "
                                 f"{run.stall_timeout_s:g} s of wall time with the simulator "
                                 f"running (experiment.stall_timeout_s): a node is stuck; "
                                 f"logs in {out / 'logs'}")
                faults.inject()
                for name, proc in procs.items():
                    if name != sim and name not in faults.down:
                        proc.check_running(name)
            sim_code = procs[sim].wait()
            if sim_code != 0:
                procs[sim].check_running(sim)
            if run.recorder and run.recorder not in faults.down:
                # the simulator's final loop status goes out as it stops: stop the recorder only
                # once this runner has it too (the recorder's copy arrives alike; it drains on
                # SIGINT)
                wait_until(lambda: watch.spin() or watch.final_loop_seen, 5.0, poll_s=0.0)
        finally:
            watch.close_progress()
            names = list(reversed(list(procs)))
            if sys.exc_info()[0] is not None:  # failing (a node exited, Ctrl-C): all at once
                codes = dict(zip(names, stop_all([procs[n] for n in names])))
            else:  # the run's end: the simulator first, then the recorder, the chain
                # (the recorder writes its backlog before it closes: tactile_servo.ros.
                # node_main.drain)
                codes = {n: procs[n].stop(DRAIN_LIMIT_S if n == run.recorder else 5.0)
                         for n in names}
    if sim_code != 0 or any(c != 0 for n, c in codes.items() if n not in faults.down):
        raise RuntimeError(f"nodes exited with {codes}; logs in {out / 'logs'}:\n"
                           + procs[sim].output()[-2000:])
    if run.recorder in faults.down:  # killed: the bag has no summary, its end is where it died
        repair_bag(bag)
    try:
        metrics = analyze_bag(bag, out)  # what `tactile-servo analyze` makes of the bag alone
    except DescriptionError as exc:  # bag_recorder.topics left the description out
        print(f"warning: {exc}; scored with the runner's own", file=sys.stderr)
        metrics = analyze_bag(bag, out, description)
    if faults.events:  # the bag has those before a killed recorder's end; the runner knows all
        metrics["process_faults"] = faults.events
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics


def wait_for_recorder(watch, exp: Experiment, procs: dict, overrides: dict) -> None:
    """Until the recorder subscribes to every topic the running nodes advertise (the ones its
    parameters select): its discovery is periodic, and a short run would otherwise lose the
    first messages of a topic found late (the simulator's own topics are held back by its
    start-up gate, ``experiment.start_when_subscribed``)."""
    # rclpy: the recorder's node module (see run_graph)
    from tactile_servo.nodes.bag_recorder import BagRecorderParams

    params = exp.config(exp.run.recorder, BagRecorderParams,
                        sets={exp.run.recorder: overrides[exp.run.recorder]})
    missing: list[str] = []

    def recorded() -> bool:
        _all_running(procs)
        watch.spin()
        missing[:] = watch.unrecorded(exp.run.recorder, params.topics, params.exclude)
        return not missing

    if not wait_until(recorded, 30.0, poll_s=0.0):
        _fail(procs, f"the recorder did not subscribe to {missing}")


class ProcessFaults:
    """The runner's fault injection (``experiment.process_faults``): kills nodes at their sim
    time (followed on /clock) and restarts them after their delay (wall clock)."""

    def __init__(self, exp: Experiment, watch, procs: dict, overrides: dict, logs: Path):
        self.pending = exp.run.kills()
        self.files = exp.files
        self.watch, self.procs, self.overrides, self.logs = watch, procs, overrides, logs
        self.down: set[str] = set()  # killed, not (yet) restarted
        self.restarts: list[tuple[float, str]] = []  # (wall time due, node)
        self.events: list[dict] = []
        if self.pending:
            watch.watch_clock()

    @property
    def idle(self) -> bool:
        return not self.pending and not self.restarts

    def inject(self) -> None:
        now = time.monotonic()
        while self.pending and self.watch.sim_time >= self.pending[0].at_s:
            fault = self.pending.pop(0)
            self.procs[fault.node].kill()
            self.down.add(fault.node)
            self._event("killed", fault.node)
            if fault.restart_after_s is not None:
                self.restarts.append((now + fault.restart_after_s, fault.node))
        for due, node in [r for r in self.restarts if r[0] <= now]:
            self.restarts.remove((due, node))
            n = sum(e["node"] == node and e["event"] == "restarted" for e in self.events) + 1
            self.procs[node] = NodeProcess(node, self.files, self.overrides[node],
                                           log_path=self.logs / f"{node}.restart{n}.log")
            self.down.discard(node)
            self._event("restarted", node)

    def _event(self, what: str, node: str) -> None:
        event = {"event": what, "node": node, "sim_time_s": round(self.watch.sim_time, 4)}
        self.events.append(event)
        self.watch.report_fault(f"{node} {what} at sim time {event['sim_time_s']:.3f} s", event)
        print(f"fault injected: {node} {what} at sim time {event['sim_time_s']:.3f} s",
              file=sys.stderr)


def _pin(procs: dict[str, NodeProcess], sim: str, cpu: int, cpus: list[int]) -> None:
    """The simulator on ``cpu`` alone, every other process on the rest (threads they start
    later inherit it)."""
    rest = set(cpus) - {cpu}
    for name, proc in procs.items():
        os.sched_setaffinity(proc.proc.pid, {cpu} if name == sim else rest)


def _all_running(procs: dict[str, NodeProcess]) -> bool:
    """NodeExitedError for a node that ended while the graph starts (its parameters refused,
    mostly): the run ends at once with the node's own reason. False: every node runs."""
    for name, proc in procs.items():
        proc.check_running(name)
    return False


class _StallWatch:
    """Whether sim time has stood still for ``timeout_s`` of wall time (from the first call)."""

    def __init__(self, timeout_s: float):
        self.timeout_s = timeout_s
        self.sim_time = -1.0
        self.since = time.monotonic()

    def stalled(self, sim_time: float) -> bool:
        now = time.monotonic()
        if sim_time != self.sim_time:
            self.sim_time, self.since = sim_time, now
        return now - self.since > self.timeout_s


def _fail(procs: dict[str, NodeProcess], message: str):
    raise RuntimeError(message + "\n" + "\n".join(
        f"--- {n} ---\n{p.output()[-1500:]}" for n, p in procs.items()))
