"""Experiment files: one ROS 2 parameter file for every node of a run, plus the run itself.

An experiment file holds a ``<node>: ros__parameters:`` section per node (so each node can be
started with ``--params-file`` on it directly, ``ros2 run`` style) and an
``experiment: ros__parameters:`` section that no node reads (no node has that name; the ROS
parameter file format needs the ``ros__parameters`` key). That section is the typed
:class:`ExperimentConfig`: which nodes to start, which one is the simulator, what the runner
waits for, the overrides per clock mode, a collection run to make missing data, and the
analysis that scores the run. Nothing in the runner knows a scenario; the file says it all.
No ROS import.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tactile_servo.core.config import (ConfigError, flatten, flatten_params, from_flat,
                                       nest_params, param)
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros import topics
from tactile_servo.spec.declared import check_declared, is_declared, is_wildcard_section

__all__ = ["ExperimentConfig", "ProcessFault", "AnalysisConfig",
           "DatasetCutConfig", "DemonstrationCutConfig", "Experiment", "load_experiment",
           "experiment_from_document", "flatten_params", "nest_params", "parse_sets",
           "one_line"]


@dataclass
class AnalysisConfig:
    module: str = param("bottle", "the scenario's analysis (tactile_servo.analysis.<module>): "
                        "reads the run back, scores it, plots it",
                        choices=("bottle", "ball", "pad"))
    reference_param: str = param("", "the node parameter holding the set point the run is "
                                 "scored against, as node.param (one source of truth: the "
                                 "controller's own)")
    reference_lateral_param: str = param("", "the same for the set point across the skin (the "
                                         "ball; '' = 0)")
    settling_band_m: float = param(0.005, "band the error must stay within to count as settled",
                                   unit="m", low=0.0, high=1.0)


@dataclass
class DatasetCutConfig:
    """A collection run: cut a DDMPC dataset from its series
    (tactile_servo.analysis.ddmpc_dataset)."""

    enabled: bool = param(False, "after the run, write DIR/dataset.npz from its bag")
    sample_every: int = param(2, "feature samples per control instant", low=1, high=100,
                              integer=True)
    order: int = param(0, "system order n; 0: from the data (the singular values of their "
                       "Hankel matrices, tactile_servo.core.bottle.system_order)", low=0, high=100,
                       integer=True)
    outputs: int = param(2, "p: 2 = (c, c_dot), 1 = c; with two inputs 4 = (c, c_dot, l, "
                         "l_dot)", choices=(1, 2, 4), integer=True)
    inputs: int = param(1, "m: 1 = the tilt (the bottle), 2 = pitch and roll (the ball)",
                        choices=(1, 2), integer=True)
    reference_m: float = param(0.13, "c_ref subtracted from c", unit="m", low=0.0, high=1.0)
    reference_lateral_m: float = param(0.0, "l_ref subtracted from the lateral position l (two "
                                       "inputs)", unit="m", low=-0.1, high=0.1)
    start_s: float = param(0.0, "window start (sim time)", unit="s", low=0.0)
    end_s: float = param(0.0, "window end (sim time; 0 = the end of the run)", unit="s",
                         low=0.0)
    horizon: int = param(50, "L, for the persistency-of-excitation check", low=1, high=2000,
                         integer=True)
    used_samples: int = param(200, "N the controller uses (the newest of the window): its "
                              "quality is judged on them; 0: on the whole window", low=0,
                              high=100000, integer=True)
    outputs_from: str = param(
        "features", "the outputs y: the features as the skin measured them (the paper's), or, "
        "a simulation's diagnostic, the contact's ground truth at the same instants (what a "
        "perfect skin would give; eps_bar stays the measured one)",
        choices=("features", "truth"))

    def check(self):
        if (self.inputs == 2) != (self.outputs == 4):
            raise ConfigError("outputs", self.outputs, "4 with inputs 2, 1 or 2 with inputs 1")


@dataclass
class DemonstrationCutConfig:
    """A teach run (paper 001): cut a demonstration from its frames
    (tactile_servo.analysis.demonstration)."""

    enabled: bool = param(False, "after the run, write DIR/demonstration.npz from the frames "
                          "of the teacher's traverse")
    teacher: str = param("pad_teacher", "the node whose motion.* parameters define the "
                         "traverse")


@dataclass(frozen=True)
class ProcessFault:
    """A node killed at sim time ``at_s``; restarted ``restart_after_s`` wall seconds later
    (None: not restarted)."""

    node: str
    at_s: float
    restart_after_s: float | None

    @classmethod
    def parse(cls, entry: str, nodes: list[str], simulator: str) -> "ProcessFault":
        node, _, when = entry.partition("@")
        at, _, restart = when.partition("+")
        try:
            fault = cls(node, float(at), float(restart) if restart else None)
        except ValueError:
            fault = None
        if (fault is None or node not in nodes or node == simulator or fault.at_s < 0
                or (fault.restart_after_s is not None and fault.restart_after_s < 0)):
            raise ConfigError("process_faults", entry, f"'node@T' or 'node@T+R' (T, R >= 0 s) "
                                                       f"with a node of {nodes} other than the "
                                                       f"simulator")
        return fault


@dataclass
class ExperimentConfig:
    name: str = param("", "the experiment's name (output folders, tables)")
    controller: str = param("", "a label for the controller under test (tables, metrics)")
    duration_s: float = param(20.0, "sim time to run", unit="s", low=0.0)
    seed: int = param(1, "simulation seed (--seed overrides)", low=0, high=2**31 - 1,
                      integer=True)
    nodes: list[str] = param([], "the nodes to start (executable = node name)")
    simulator: str = param("bottle_sim", "the simulator node: started last, its end ends the run")
    recorder: str = param("bag_recorder", "the recorder node ('' = none); gets output_dir")
    wait_for_edges: list[str] = param(
        [topics.FEATURES, topics.TILT], "topics that must each have a "
        "publisher and a subscriber before the simulator starts (the controller graph is up)")
    start_when_subscribed: list[str] = param(
        [f"{topics.SKIN_FRAME}:2", topics.CONTACT_TRUTH, topics.JOINT_STATES, topics.SKIN_LAYOUT,
         topics.CLOCK],
        "the simulator's clock.start_when_subscribed: sim time holds at 0 until these have "
        "readers (the recorder and the features see the first frame)")
    seed_param: str = param("sim.seed", "the simulator's seed parameter")
    sim_time_nodes: list[str] = param(
        ["bag_recorder"], "nodes that run on the simulator's /clock (use_sim_time): those that "
        "read the ROS clock (the recorder's log times); the others work from message stamps "
        "and would only pay for a /clock message per frame")
    lockstep_sets: list[str] = param([], "node.param=value applied in lockstep runs")
    realtime_sets: list[str] = param([], "node.param=value applied in real-time runs")
    collect: str = param("", "collection experiment to run first when the file named by "
                         "collect_param is missing")
    collect_param: str = param("", "node.param naming the file the collection makes")
    process_faults: list[str] = param(
        [], "fault injection by the runner: 'node@T' kills the node (SIGKILL) at sim time T, "
        "'node@T+R' restarts it R wall seconds later (every node its own process only)")
    stall_timeout_s: float = param(
        60.0, "the runner stops a run (an error naming the sim time) whose simulator is alive "
        "but whose sim time has not advanced for this long: a stuck node instead of a hang "
        "(above the simulator's own clock.start_timeout_s, whose error says more)",
        unit="s", low=1.0)
    analysis: AnalysisConfig = field(default_factory=AnalysisConfig)
    dataset: DatasetCutConfig = field(default_factory=DatasetCutConfig)
    demonstration: DemonstrationCutConfig = field(default_factory=DemonstrationCutConfig)

    def kills(self) -> list["ProcessFault"]:
        """``process_faults`` parsed, in time order."""
        return sorted((ProcessFault.parse(e, self.nodes, self.simulator)
                       for e in self.process_faults), key=lambda f: f.at_s)

    def check(self):
        self.kills()
        for key in ("name", "controller"):
            if not getattr(self, key):
                raise ConfigError(key, getattr(self, key), "a non-empty string")
        if self.simulator not in self.nodes:
            raise ConfigError("simulator", self.simulator, f"one of nodes {self.nodes}")
        unknown = [n for n in self.sim_time_nodes if n not in self.nodes]
        if unknown:
            raise ConfigError("sim_time_nodes", self.sim_time_nodes, f"nodes of {self.nodes}")
        if self.recorder and self.recorder not in self.nodes:
            raise ConfigError("recorder", self.recorder, f"'' or one of nodes {self.nodes}")
        if bool(self.collect) != bool(self.collect_param):
            raise ConfigError("collect_param", self.collect_param, "set together with collect")


@dataclass
class Experiment:
    path: Path
    run: ExperimentConfig
    params: dict[str, dict[str, Any]] = field(default_factory=dict)  # node -> dotted -> value
    files: list[Path] = field(default_factory=list)  # params files, base first (``extends``)
    section: dict[str, Any] = field(default_factory=dict)  # the experiment section, dotted
    shared: dict[str, Any] = field(default_factory=dict)  # the ``/**`` sections, dotted
    # node.param of the shared sections that a node does not declare: ignored for it
    ignored_shared: list[str] = field(default_factory=list)

    def document(self) -> dict:
        """The experiment as one self-contained file (``extends`` resolved, base values under
        this file's): what a bag carries, so that it is analysed without the files."""
        doc = {"experiment": {"ros__parameters": nest_params(self.section)}}
        if self.shared:
            doc["/**"] = {"ros__parameters": nest_params(self.shared)}
        for node, values in self.params.items():
            doc[node] = {"ros__parameters": nest_params(values)}
        return doc

    @property
    def name(self) -> str:
        return self.run.name

    @property
    def nodes(self) -> list[str]:
        return self.run.nodes

    def node_params(self, node: str, strip: str = "") -> dict[str, Any]:
        """Dotted parameters of ``node``; with ``strip``, only those under that prefix, without it."""
        p = self.params.get(node, {})
        if not strip:
            return dict(p)
        return {k[len(strip):]: v for k, v in p.items() if k.startswith(strip)}

    def param(self, dotted: str, default: Any = None, overrides: dict | None = None) -> Any:
        """``node.param`` as a run used it: the run's ``overrides`` (node -> dotted -> value)
        first, then the file (``default`` if neither sets it)."""
        node, _, name = dotted.partition(".")
        mine = (overrides or {}).get(node, {})
        return mine[name] if name in mine else self.params.get(node, {}).get(name, default)

    def config(self, node: str, cls: type, strip: str = "", sets: dict | None = None):
        """A validated config dataclass from a node's section and ``sets`` (overrides of that
        node, dotted); ConfigError names the file."""
        values = self.node_params(node)
        values.update((sets or {}).get(node, {}))
        if strip:
            values = {k[len(strip):]: v for k, v in values.items() if k.startswith(strip)}
        try:
            return from_flat(cls, values)
        except ConfigError as exc:
            raise ConfigError(f"{self.path}: {node}.{strip}{exc.name}", exc.value,
                              exc.allowed) from exc


def parse_sets(sets: list[str], exp: Experiment) -> dict[str, dict]:
    """``node.param=value`` (value in YAML) -> {node: {param: value}}, for nodes of ``exp`` and
    parameters they declare (ConfigError otherwise, before anything starts)."""
    out: dict[str, dict] = {}
    for item in sets:
        key, sep, value = item.partition("=")
        node, dot, name = key.partition(".")
        if not sep or not dot or node not in exp.nodes:
            raise ConfigError(f"--set {item}", item, f"node.param=value with node one of "
                                                     f"{exp.nodes}")
        check_declared(node, {name: value}, "--set ")
        try:
            out.setdefault(node, {})[name] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {item}", value, f"a YAML value ({one_line(exc)})") from exc
    return out


def one_line(exc: Exception) -> str:
    """An exception's text on one line (YAML's errors span several)."""
    return " ".join(str(exc).split())


def _read_file(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, dict, list[Path]]:
    """(experiment section, node params, params files in order) of an experiment file, with
    the file it ``extends`` (if any) underneath: its values first, this file's over them."""
    if path in seen:
        raise ConfigError(f"{path}: experiment.extends", str(path), "a file that does not "
                                                                    "extend itself")
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}", None, f"a YAML experiment file ({one_line(exc)})") from exc
    section, params = _sections(doc, path)
    base = section.pop("extends", "")
    if not isinstance(base, str):
        raise ConfigError(f"{path}: experiment.extends", base, "an experiment file's path")
    if not base:
        return section, params, [path]
    base_path = resolve_config_path(base)
    if not base_path.is_file():
        raise ConfigError(f"{path}: experiment.extends", base, "an experiment file (relative: "
                                                               "config/)")
    base_section, base_params, files = _read_file(base_path, seen + (path,))
    for node, values in params.items():
        base_params.setdefault(node, {}).update(values)
    return {**base_section, **section}, base_params, files + [path]


def _sections(doc: Any, path: Path) -> tuple[dict, dict]:
    """(experiment section, node params), dotted, of one parsed file; a wildcard section
    (``/**``) is kept under its own name."""
    if not isinstance(doc, dict) or "experiment" not in doc:
        raise ConfigError(f"{path}: experiment", None, "an 'experiment:' section")
    sections = {}
    for name, sec in doc.items():
        # as rcl reads a parameter file: a node's section holds ros__parameters and nothing
        # else, and that is a mapping (or empty)
        params = sec.get("ros__parameters") if isinstance(sec, dict) else None
        if sec is not None and (not isinstance(sec, dict) or set(sec) - {"ros__parameters"}) \
                or params is not None and not isinstance(params, dict):
            # what is wrong: its keys, or what ros__parameters holds
            shown = (sorted(sec) if set(sec) - {"ros__parameters"} else params) \
                if isinstance(sec, dict) else sec
            raise ConfigError(f"{path}: {name}", shown, f"a '{name}: ros__parameters:' mapping "
                              f"and nothing else")
        sections[name] = flatten_params(params or {})
    return sections.pop("experiment"), sections


def experiment_from_document(doc: dict, path: str | Path) -> Experiment:
    """An experiment from :meth:`Experiment.document` (e.g. read from a bag); ``path`` is where
    it came from (messages only). It may not ``extend`` another file."""
    section, params = _sections(doc, Path(path))
    if section.get("extends"):
        raise ConfigError(f"{path}: experiment.extends", section["extends"],
                          "nothing: a self-contained experiment document")
    # a recorded document is read as it was run: parameters since renamed are not refused
    return _experiment(Path(path), section, params, [], check=False)


def load_experiment(path: str | Path, given: str | Path | None = None) -> Experiment:
    """An experiment file. ``experiment.extends: experiments/OTHER.yaml`` makes it a variant:
    the other file's sections underneath, this file's values over them (the nodes get both as
    ``--params-file``, in that order, which ROS merges the same way). ``given``: the path as
    the user typed it (error messages)."""
    path = Path(path)
    if not path.is_file():
        where = f" (looked for {path})" if given is not None and str(given) != str(path) else ""
        raise FileNotFoundError(f"experiment file '{given or path}' not found{where}"
                                f"{_near_experiments(path)}")
    section, params, files = _read_file(path)
    return _experiment(path, section, params, files)


def _near_experiments(path: Path) -> str:
    """A hint for a missing experiment file: the closest names in its folder."""
    folder = path.parent if path.parent.is_dir() else resolve_config_path("experiments")
    names = sorted(p.name for p in folder.glob("*.yaml")) if folder.is_dir() else []
    near = difflib.get_close_matches(path.name, names, n=3, cutoff=0.5)
    return f"; did you mean {', '.join(str(folder / n) for n in near)}?" if near else ""


def _experiment(path: Path, section: dict, params: dict, files: list[Path],
                check: bool = True) -> Experiment:
    known = {i.name for i in flatten(ExperimentConfig)}
    unknown = sorted(set(section) - known)
    if unknown:  # a typo would silently keep a default
        raise ConfigError(f"{path}: experiment.{unknown[0]}", section[unknown[0]],
                          f"a parameter of the experiment section ({', '.join(sorted(known))})")
    try:
        run = from_flat(ExperimentConfig, section)
    except ConfigError as exc:
        raise ConfigError(f"{path}: experiment.{exc.name}", exc.value, exc.allowed) from exc
    shared = {k: v for name, sec in params.items() if is_wildcard_section(name)
              for k, v in sec.items()}
    params = {n: v for n, v in params.items() if not is_wildcard_section(n)}
    unknown_nodes = [n for n in params if n not in run.nodes]
    if unknown_nodes:
        raise ConfigError(f"{path}: {unknown_nodes[0]}", None,
                          f"a node listed in experiment.nodes {run.nodes}")
    ignored: list[str] = []
    if check:
        for node, values in params.items():
            check_declared(node, values, f"{path}: ")
    if shared:  # a wildcard section reaches every node that declares its key (ROS's rule)
        for node in run.nodes:
            mine = params.setdefault(node, {})
            for key, value in shared.items():
                if is_declared(node, key):
                    mine.setdefault(key, value)  # the node's own section wins
                else:
                    ignored.append(f"{node}.{key}")
    return Experiment(path, run, params, files, section, shared, ignored)

