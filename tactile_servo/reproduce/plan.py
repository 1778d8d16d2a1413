"""What ``tactile-servo reproduce`` runs: the runs of every claim, as sweep tasks.

The sizes (seeds, scenario counts, the push ladder, the calibration map's points) come from
``config/reproduce.yaml`` (:class:`ReproduceSpec`, a ``full`` and a ``quick`` form); the runs
themselves are the shipped experiment files, unchanged but for what a group states (no pushes,
one push of the ladder, another bottle). A group is the runs one or more claims read
(:mod:`tactile_servo.reproduce.claims`). No ROS, no PyBullet.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from tactile_servo.bench.calibration_map import (NO_PUSHES, MapSpec, ladder_sets, map_tasks,
                                                 point_id)
from tactile_servo.core.config import ConfigError
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.experiment import load_experiment
from tactile_servo.spec.scenarios import load_scenario_set
from tactile_servo.studies.dispatch import RunTask

__all__ = ["SPEC_FILE", "FORMS", "PAPERS", "LADDER_PUSH_S", "EXPERIMENTS", "ReproduceSpec",
           "load_spec", "RunGroup", "groups", "map_spec", "tasks_of", "estimate_s"]

SPEC_FILE = "reproduce.yaml"  # under config/
PAPERS = ("000", "001", "beyond")
FORMS = ("full", "quick")
MASS = "bottle_sim.sim.world.bottle.mass_kg"
LADDER_PUSH_S = 3.0  # the ladder's push: after the bottle has settled on the skin
LADDER_RUN_S = 8.0  # 5 s after it: the settling window and some
# the experiment files the claims run (under config/)
EXPERIMENTS = {
    "pid": "experiments/bottle_pid.yaml",
    "ddmpc": "experiments/bottle_ddmpc.yaml",
    "jacobian_object1": "experiments/jacobian_object1.yaml",
    "jacobian_object2": "experiments/jacobian_object2.yaml",
    "jacobian_object3": "experiments/jacobian_object3.yaml",
    "fixed_object1": "experiments/jacobian_fixed_object1.yaml",
    "fixed_object2": "experiments/jacobian_fixed_object2.yaml",
    "ball_pid": "experiments/ball_pid.yaml",
    "ball_ddmpc": "experiments/ball_ddmpc.yaml",
}
SCENARIOS = {"bottle": "scenarios/bottle_eval.yaml", "pad": "scenarios/pad_eval.yaml",
             "ball": "scenarios/ball_eval.yaml"}
# wall seconds of one run in its own process on this 2-core machine (2026-12-23): starting
# Python and the world, then per simulated second (in process, one worker per core)
STARTUP_S = 2.5
WALL_PER_SIM_S = {"bottle": 0.40, "pad": 0.17, "ball": 0.45}


@dataclass(frozen=True)
class ReproduceSpec:
    """How many runs each claim gets (``config/reproduce.yaml``, one form of it)."""

    seeds: list[int] = field(default_factory=lambda: [1, 2, 3, 4, 5])
    bottle_eval_count: int = 15
    ladder_n_s: list[float] = field(default_factory=lambda: [0.06, 0.1, 0.13, 0.17, 0.22])
    ladder_seeds: list[int] = field(default_factory=lambda: [1, 2, 3, 4, 5])
    mass_kg: list[float] = field(default_factory=lambda: [0.35, 0.7])
    mass_seeds: list[int] = field(default_factory=lambda: [1, 2, 3])
    pad_seeds: list[int] = field(default_factory=lambda: [1, 2, 3, 4, 5])
    pad_eval_count: int = 6
    ball_eval_count: int = 8
    map_scales: list[float] = field(default_factory=lambda: [0.25, 0.6, 1.0])
    map_lags_s: list[float] = field(default_factory=lambda: [0.03])
    map_seeds: list[int] = field(default_factory=lambda: [1, 2])
    map_ladder_n_s: list[float] = field(default_factory=lambda: [0.1, 0.17, 0.22])
    workers: int = 2
    duration_s: float | None = None  # the bottle's and ball's runs' sim seconds (None: the files')
    form: str = "full"

    def check(self) -> None:
        lists = ("seeds", "ladder_n_s", "ladder_seeds", "mass_kg", "mass_seeds", "pad_seeds",
                 "map_scales", "map_lags_s", "map_seeds", "map_ladder_n_s")
        for name in lists:
            value = getattr(self, name)
            if not isinstance(value, list) or not value:
                raise ConfigError(name, value, "a non-empty list")
        for name in ("seeds", "ladder_seeds", "mass_seeds", "pad_seeds", "map_seeds"):
            if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                       for v in getattr(self, name)):
                raise ConfigError(name, getattr(self, name), "seeds: integers >= 0")
        for name in ("ladder_n_s", "mass_kg", "map_scales", "map_lags_s", "map_ladder_n_s"):
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) and v >= 0 for v in getattr(self, name)):
                raise ConfigError(name, getattr(self, name), "finite numbers >= 0")
        if self.ladder_n_s != sorted(self.ladder_n_s) or \
                self.map_ladder_n_s != sorted(self.map_ladder_n_s):
            raise ConfigError("ladder_n_s", self.ladder_n_s, "push sizes in increasing order")
        for name in ("bottle_eval_count", "pad_eval_count", "ball_eval_count", "workers"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ConfigError(name, value, "an integer >= 1")
        if self.duration_s is not None and not (isinstance(self.duration_s, (int, float))
                                                and 1.0 <= self.duration_s <= 600.0):
            raise ConfigError("duration_s", self.duration_s, "null or 1 .. 600 [s]")


def load_spec(form: str = "full", path: str | Path = SPEC_FILE) -> ReproduceSpec:
    """One form of the spec file (relative: config/), validated; a ConfigError names the
    entry."""
    file = resolve_config_path(path)
    doc = yaml.safe_load(Path(file).read_text()) or {}
    if form not in FORMS or not isinstance(doc.get(form), dict):
        raise ConfigError(form, doc.get(form), f"a mapping under one of {FORMS} ({file})")
    body = doc[form]
    known = {f.name for f in dataclasses.fields(ReproduceSpec)} - {"form"}
    unknown = sorted(set(body) - known)
    if unknown:
        raise ConfigError(f"{form}.{unknown[0]}", body[unknown[0]],
                          f"one of {', '.join(sorted(known))} ({file})")
    spec = ReproduceSpec(**body, form=form)
    try:
        spec.check()
    except ConfigError as exc:
        raise ConfigError(f"{form}.{exc.name}", exc.value, f"{exc.allowed} ({file})") from None
    return spec


@dataclass(frozen=True)
class RunGroup:
    """Runs of one experiment that claims read together: ``runs`` are (label, seed, sets,
    sim seconds or None)."""

    name: str
    paper: str  # whose claims read it: "000", "001" or "beyond"
    experiment: str  # key of EXPERIMENTS
    runs: tuple[tuple[str, int, tuple[str, ...], float | None], ...]
    figures: bool = False  # each run's series and plots (the figures drawn from it need them)

    @property
    def kind(self) -> str:
        return ("pad" if self.experiment.startswith(("jacobian", "fixed")) else
                "ball" if self.experiment.startswith("ball") else "bottle")


def _scenario_runs(kind: str, count: int, extra: tuple[str, ...] = (),
                   duration_s: float | None = None) -> tuple:
    scenario_set = load_scenario_set(resolve_config_path(SCENARIOS[kind]))
    return tuple((sc.id, sc.sim_seed, tuple(sc.sets()) + extra, duration_s)
                 for sc in scenario_set.scenarios(count))


def groups(spec: ReproduceSpec) -> list[RunGroup]:
    """Every group of runs of the report (the calibration map's are :func:`map_spec`'s)."""
    d = spec.duration_s
    no_push = tuple(NO_PUSHES)

    def seeds(seeds, sets=(), duration=d):
        return tuple((f"seed-{s}", s, tuple(sets), duration) for s in seeds)

    ladder = tuple((f"push-{size:g}-seed-{s}", s, tuple(ladder_sets(size, s, LADDER_PUSH_S)),
                    d or LADDER_RUN_S)
                   for size in spec.ladder_n_s for s in spec.ladder_seeds)
    mass = tuple((f"mass-{m:g}-seed-{s}", s, (f"{MASS}={m:g}",), d)
                 for m in spec.mass_kg for s in spec.mass_seeds)
    out = []
    for key in ("pid", "ddmpc"):
        out += [RunGroup(f"{key}_undisturbed", "000", key, seeds(spec.seeds, no_push), True),
                RunGroup(f"{key}_pushes", "000", key, seeds(spec.seeds[:1]), True),
                RunGroup(f"{key}_eval", "000", key,
                         _scenario_runs("bottle", spec.bottle_eval_count, duration_s=d)),
                RunGroup(f"{key}_ladder", "000", key, ladder)]
    out.append(RunGroup("pid_eval_no_pushes", "000", "pid",
                        _scenario_runs("bottle", spec.bottle_eval_count, no_push, d)))
    out.append(RunGroup("ddmpc_mass", "000", "ddmpc", mass, True))
    # the pad's runs keep their files' durations: a shorter one ends before the last step
    for obj in ("object1", "object2"):
        out += [RunGroup(f"jacobian_{obj}", "001", f"jacobian_{obj}",
                         seeds(spec.pad_seeds, duration=None), True),
                RunGroup(f"fixed_{obj}", "001", f"fixed_{obj}",
                         seeds(spec.pad_seeds, duration=None), True)]
    for obj in ("object1", "object2", "object3"):
        out.append(RunGroup(f"jacobian_{obj}_eval", "beyond", f"jacobian_{obj}",
                            _scenario_runs("pad", spec.pad_eval_count)))
    for key in ("ball_pid", "ball_ddmpc"):
        out.append(RunGroup(f"{key}_eval", "beyond", key,
                            _scenario_runs("ball", spec.ball_eval_count, duration_s=d), True))
    return out


def map_spec(spec: ReproduceSpec) -> MapSpec:
    """The calibration map the report draws (the shipped controllers at every point)."""
    return MapSpec(scales=list(spec.map_scales), lags_s=list(spec.map_lags_s),
                   seeds=list(spec.map_seeds), ladder_n_s=list(spec.map_ladder_n_s),
                   pid=EXPERIMENTS["pid"], ddmpc=EXPERIMENTS["ddmpc"],
                   ladder_push_s=LADDER_PUSH_S, ladder_run_s=spec.duration_s or LADDER_RUN_S)


def tasks_of(spec: ReproduceSpec, out: Path,
             papers: tuple[str, ...] = PAPERS) -> tuple[list[RunTask], list[RunTask]]:
    """(the groups' tasks, the map's tasks) of the claims of ``papers``: every run under
    ``out/runs/<group>/<label>`` and ``out/map/`` (the map's: beyond both papers)."""
    tasks = []
    for g in groups(spec):
        if g.paper not in papers:
            continue
        path = str(resolve_config_path(EXPERIMENTS[g.experiment]))
        for label, seed, sets, duration in g.runs:
            tasks.append(RunTask(f"{g.name}-{label}", path, seed, sets,
                                 str(out / "runs" / g.name / label), figures=g.figures,
                                 duration_s=duration,
                                 point={"group": g.name, "label": label, "kind": g.kind}))
    if "beyond" not in papers:
        return tasks, []
    shipped = {"pid": EXPERIMENTS["pid"], "ddmpc": EXPERIMENTS["ddmpc"]}
    mspec = map_spec(spec)
    per_point = {point_id(s, lag): shipped for s, lag in mspec.points()}
    map_runs = map_tasks(mspec, per_point, out / "map")
    if spec.duration_s is not None:
        map_runs = [dataclasses.replace(t, duration_s=spec.duration_s) for t in map_runs]
    return tasks, map_runs


def estimate_s(tasks: list[RunTask], workers: int) -> float:
    """The wall time ``tasks`` will take on ``workers`` workers (:data:`WALL_PER_SIM_S`)."""
    durations: dict[str, float] = {}
    total = 0.0
    for t in tasks:
        if t.experiment not in durations:
            durations[t.experiment] = load_experiment(t.experiment).run.duration_s
        sim_s = durations[t.experiment] if t.duration_s is None else t.duration_s
        total += STARTUP_S + WALL_PER_SIM_S[t.point.get("kind", "bottle")] * sim_s
    return total / max(1, min(workers, 2))
