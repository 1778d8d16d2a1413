"""The bottle scenario (paper 000) read back: series, metrics (tactile_servo.core.bottle.metrics).

Series come from a bag (:func:`series_from_bag`, decoded with the project's codecs) or from the
in-process driver (:class:`SeriesRecorder`); :func:`score` takes either. Figures:
:mod:`tactile_servo.analysis.bottle_plots`.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from tactile_servo.analysis.recording import BagInfo, decoded_messages
from tactile_servo.core.bottle.metrics import compute_metrics
from tactile_servo.core.config import ConfigError
from tactile_servo.ros import topics
from tactile_servo.spec.experiment import Experiment

__all__ = ["BottleSeries", "SeriesRecorder", "series_from_bag", "save_series", "run_series",
           "SERIES_NAME",
           "score", "ddmpc_solver_stats",
           "reference", "push_schedule", "acted_pushes", "disturbance_times", "fault_spans", "excused_windows"]

TRUTH_TOPIC = topics.absolute(topics.CONTACT_TRUTH)
FEATURES_TOPIC = topics.absolute(topics.FEATURES)
TILT_TOPIC = topics.absolute(topics.TILT)
COMMAND_TOPIC = topics.absolute(topics.JOINT_COMMANDS)
DDMPC_STATUS_TOPIC = topics.absolute(topics.DDMPC_STATUS)
DIAGNOSTICS_TOPIC = topics.DIAGNOSTICS
SERIES_NAME = "series.npz"  # an in-process run's series (a graph run has its bag)


@dataclass
class BottleSeries:
    """A run's time series, each sorted by its header stamps (sim time)."""

    t_truth: np.ndarray
    c_true: np.ndarray  # contact position c [m]
    v_true: np.ndarray  # dc/dt [m/s]
    gap: np.ndarray  # bottle-skin gap [m]
    t_features: np.ndarray
    c_meas: np.ndarray
    v_meas: np.ndarray
    in_contact: np.ndarray  # bool
    t_tilt: np.ndarray
    alpha: np.ndarray  # tilt command [rad]
    t_command: np.ndarray
    q_command: np.ndarray  # (k, joints) joint position commands [rad]
    ddmpc_status: list[dict] = field(default_factory=list)  # per control instant, with "t"
    message_counts: dict[str, int] = field(default_factory=dict)
    fault_events: list[tuple[float, str, str]] = field(default_factory=list)  # (t, kind, edge)
    # across the skin (the ball's second axis; recorded for the bottle too), on the same stamps
    l_true: np.ndarray = field(default_factory=lambda: np.zeros(0))  # lateral position [m]
    vl_true: np.ndarray = field(default_factory=lambda: np.zeros(0))  # its rate [m/s]
    l_meas: np.ndarray = field(default_factory=lambda: np.zeros(0))
    vl_meas: np.ndarray = field(default_factory=lambda: np.zeros(0))
    roll: np.ndarray = field(default_factory=lambda: np.zeros(0))  # roll command, NaN: none

    @property
    def end_s(self) -> float:
        """Sim time of the last ground-truth sample (where a bag cut short ends)."""
        return float(self.t_truth[-1]) if len(self.t_truth) else 0.0

    @property
    def start_s(self) -> float:
        """Sim time of the first ground-truth sample (a recorder that came late starts later)."""
        return float(self.t_truth[0]) if len(self.t_truth) else 0.0

    def save(self, path: str | Path) -> None:
        """The series as one ``.npz``: the arrays, and the rest as JSON (:meth:`load`)."""
        arrays = {f.name: getattr(self, f.name) for f in fields(self)
                  if isinstance(getattr(self, f.name), np.ndarray)}
        rest = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in arrays}
        np.savez_compressed(path, **arrays, extra=np.array(json.dumps(rest)))

    @classmethod
    def load(cls, path: str | Path) -> "BottleSeries":
        with np.load(path) as data:
            values = {k: data[k] for k in data.files if k != "extra"}
            rest = json.loads(str(data["extra"]))
        rest["fault_events"] = [tuple(e) for e in rest["fault_events"]]
        return cls(**values, **rest)


class SeriesRecorder:
    """Collects a run's samples as they happen (the in-process loop; the bag reader)."""

    def __init__(self):
        self.truth: list[tuple] = []
        self.features: list[tuple] = []
        self.tilt: list[tuple] = []
        self.command: list[tuple] = []
        self.ddmpc_status: list[dict] = []
        self.fault_events: list[tuple[float, str, str]] = []
        self.counts: dict[str, int] = {}

    def series(self) -> BottleSeries:
        def cols(rows, n):
            rows = sorted(rows, key=lambda r: r[0])  # stable: ties keep arrival order
            return [np.array([r[i] for r in rows]) for i in range(n)]

        t_truth, c, v, gap, l_true, vl_true = cols(self.truth, 6)
        t_feat, c_m, v_m, contact, l_m, vl_m = cols(self.features, 6)
        t_tilt, alpha, roll = cols(self.tilt, 3)
        rows = sorted(self.command, key=lambda r: r[0])
        t_cmd = np.array([r[0] for r in rows])
        q = np.array([r[1] for r in rows]) if rows else np.zeros((0, 0))
        return BottleSeries(t_truth, c, v, gap, t_feat, c_m, v_m, contact.astype(bool), t_tilt,
                            alpha, t_cmd, q, sorted(self.ddmpc_status, key=lambda r: r["t"]),
                            dict(self.counts), sorted(self.fault_events), l_true, vl_true, l_m,
                            vl_m, roll.astype(float))


def series_from_bag(bag: str | Path, info: BagInfo | None = None) -> BottleSeries:
    """The run's series from its bag, in one pass (``info``: a :class:`BagInfo` to fill on the
    way)."""
    # the ROS message packages (the ros extra): scoring in process needs none of them
    from tactile_servo.ros.codecs import (from_time, read_ddmpc_status, read_features_message,
                                          read_truth_message, status_values)

    info = BagInfo() if info is None else info
    rec = SeriesRecorder()
    rec.counts = info.counts
    wanted = {TRUTH_TOPIC, FEATURES_TOPIC, TILT_TOPIC, COMMAND_TOPIC, DDMPC_STATUS_TOPIC,
              DIAGNOSTICS_TOPIC}
    for topic, msg in decoded_messages(bag, wanted, info):
        if topic == FEATURES_TOPIC:
            f = read_features_message(msg)
            rec.features.append((f.stamp_s, f.position_m, f.velocity_m_s, f.in_contact,
                                 f.lateral_m, f.lateral_velocity_m_s))
        elif topic == TRUTH_TOPIC:
            t = read_truth_message(msg)
            rec.truth.append((t.stamp_s, t.position_m, t.velocity_m_s, t.gap_m, t.lateral_m,
                              t.lateral_velocity_m_s))
        elif topic == TILT_TOPIC:
            roll = msg.position[1] if len(msg.position) > 1 else math.nan
            rec.tilt.append((from_time(msg.header.stamp), msg.position[0], roll))
        elif topic == COMMAND_TOPIC:
            rec.command.append((from_time(msg.header.stamp), list(msg.position)))
        elif topic == DIAGNOSTICS_TOPIC:
            for status in msg.status:
                if status.name.endswith(topics.FAULTS_SUFFIX):
                    v = status_values(status)
                    rec.fault_events.append((float(v["time_s"]), v["kind"], v["edge"]))
        else:
            rec.ddmpc_status.append(read_ddmpc_status(msg))
    rec.fault_events += [(e["sim_time_s"], f"{e['node']} {e['event']}", "event")
                         for e in info.process_faults]
    return rec.series()


def save_series(s: BottleSeries, folder: Path) -> None:
    """Leave an in-process run's series in its folder (what :func:`run_series` reads)."""
    folder.mkdir(parents=True, exist_ok=True)
    s.save(folder / SERIES_NAME)


def run_series(folder: str | Path) -> BottleSeries:
    """The series of a run's output folder: from its bag (the graph driver) or from the
    series file the in-process driver leaves."""
    folder = Path(folder)
    if (folder / "bag").is_dir():
        return series_from_bag(folder / "bag")
    if (folder / SERIES_NAME).is_file():
        return BottleSeries.load(folder / SERIES_NAME)
    raise FileNotFoundError(f"{folder}: no bag/ and no {SERIES_NAME}: not a bottle run's folder")


def ddmpc_solver_stats(rows: list[dict]) -> dict:
    """Solves, fallbacks (by step status), solves over the time budget (used or not), solve time
    percentiles, iterations, the worst slack ratio of bound (10)."""
    if not rows:
        return {"solves": 0}
    times = np.array([float(r["solve_time_ms"]) for r in rows])
    iters = np.array([int(r["iterations"]) for r in rows])
    ratio = np.array([float(r["slack_ratio"]) for r in rows])
    fallbacks: dict[str, int] = {}
    for r in rows:
        if not r["ok"]:
            fallbacks[r["status"]] = fallbacks.get(r["status"], 0) + 1
    ok = np.isfinite(ratio)
    over = sum(r["status"].endswith("OVER_TIME_BUDGET") for r in rows)
    return {"solves": len(rows), "fallbacks": fallbacks, "over_time_budget": int(over),
            "solve_time_ms": {"p50": float(np.median(times)),
                              "p99": float(np.percentile(times, 99)),
                              "max": float(times.max())},
            "iterations": {"p50": float(np.median(iters)), "max": int(iters.max())},
            "max_slack_ratio": float(ratio[ok].max()) if ok.any() else None}


def reference(exp: Experiment, overrides: dict | None = None) -> float:
    """The set point, from the parameter ``analysis.reference_param`` names (a run's override
    of it first)."""
    name = exp.run.analysis.reference_param
    value = exp.param(name, overrides=overrides) if name else None
    if value is None:
        raise ConfigError(f"{exp.path}: experiment.analysis.reference_param", name,
                          "node.param of a parameter this file sets")
    return float(value)


def push_schedule(exp: Experiment, overrides: dict | None = None,
                  impulses: tuple[str, ...] = ("impulses_n_s",)) -> list[tuple[float, ...]]:
    """The scheduled pushes as the run had them, by time: (sim time [s], each of the
    simulator's ``impulses`` parameters [N s]); the bottle's one is + towards the wrist."""
    key = f"{exp.run.simulator}.sim.world.disturbance."
    columns = [exp.param(key + name, [], overrides) for name in impulses]
    return sorted((float(t), *map(float, row)) for t, *row in zip(
        exp.param(key + "times_s", [], overrides), *columns))


def acted_pushes(pushes: list[tuple[float, ...]], span_s: tuple[float, float],
                 fell_at_s: float | None) -> list[tuple[float, ...]]:
    """The pushes of a schedule that acted in a run: within its span, and not after the body
    fell."""
    until = fell_at_s if fell_at_s is not None else span_s[1]
    return [p for p in pushes if span_s[0] <= p[0] <= until]


def disturbance_times(exp: Experiment, overrides: dict | None = None) -> list[float]:
    """The pushes' sim times as the run had them (its override of the schedule first)."""
    return sorted(float(t) for t in exp.param(
        f"{exp.run.simulator}.sim.world.disturbance.times_s", [], overrides))


LANDING_S = 0.3  # after a lift: the bottle drops 1 mm and comes to rest on the skin


def fault_spans(s: BottleSeries) -> list[tuple[float, float, str]]:
    """(start, end, kind) of each injected fault (end = start for instantaneous ones)."""
    spans, open_ = [], {}
    for t, kind, edge in s.fault_events:
        if edge == "event" or (edge == "start" and kind == "tactels_die"):  # an instant
            spans.append((t, t, kind))
        elif edge == "start":
            open_[kind] = t
        elif kind in open_:
            spans.append((open_.pop(kind), t, kind))
    spans += [(t, s.end_s, kind) for kind, t in open_.items()]
    return sorted(spans)


def excused_windows(s: BottleSeries) -> list[tuple[float, float]]:
    """Lift faults (from the run's fault events) and their landings: not falls, not errors."""
    starts = [t for t, kind, edge in s.fault_events if kind == "lift" and edge == "start"]
    ends = [t for t, kind, edge in s.fault_events if kind == "lift" and edge == "end"]
    return [(a, (ends[i] if i < len(ends) else math.inf) + LANDING_S)
            for i, a in enumerate(starts)]


def score(s: BottleSeries, exp: Experiment, *, seed: int, duration_s: float,
          wall_time_s: float, overrides: dict | None = None) -> dict:
    ref = reference(exp, overrides)
    m = compute_metrics(controller=exp.run.controller, seed=seed, t=s.t_truth, c_true=s.c_true,
                        gap=s.gap, t_cmd=s.t_tilt, alpha=s.alpha, reference_m=ref,
                        disturbance_times_s=disturbance_times(exp, overrides),
                        duration_s=duration_s,
                        wall_time_s=wall_time_s,
                        settling_band_m=exp.run.analysis.settling_band_m,
                        excused_windows_s=excused_windows(s)).to_dict()
    m["experiment"] = exp.name
    m["reference_m"] = ref
    m["message_counts"] = s.message_counts
    if s.fault_events:
        m["fault_events"] = [{"time_s": t, "kind": k, "edge": e} for t, k, e in s.fault_events]
    if s.ddmpc_status or DDMPC_STATUS_TOPIC in s.message_counts:
        m["ddmpc"] = ddmpc_solver_stats(s.ddmpc_status)
    return m
