"""The bottle scenario (paper 000) read back: series, metrics (tactile_servo.core.metrics), plots.

Series come from a bag (:func:`series_from_bag`, decoded with the project's codecs) or from the
in-process loop (:class:`SeriesRecorder`); :func:`score` and :func:`plot` take either.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tactile_servo.core.metrics import compute_metrics
from tactile_servo.experiment_file import Experiment

__all__ = ["BottleSeries", "SeriesRecorder", "VelocityNoise", "velocity_noise", "series_from_bag",
           "score", "plot", "report_figures", "plot_velocity_noise", "plot_ddmpc_status",
           "ddmpc_solver_stats", "TRUTH_TOPIC", "FEATURES_TOPIC", "TILT_TOPIC", "COMMAND_TOPIC",
           "DDMPC_STATUS_TOPIC"]

TRUTH_TOPIC = "/sim/contact_truth"
FEATURES_TOPIC = "/tactile/features"
TILT_TOPIC = "/controller/forearm_tilt"
COMMAND_TOPIC = "/joint_commands"
DDMPC_STATUS_TOPIC = "/controller/ddmpc_status"
FAULTS_SUFFIX = ": faults"  # the simulator's status for injected faults (sim_bridge.sim_node)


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

    @property
    def end_s(self) -> float:
        """Sim time of the last ground-truth sample (where a bag cut short ends)."""
        return float(self.t_truth[-1]) if len(self.t_truth) else 0.0

    @property
    def start_s(self) -> float:
        """Sim time of the first ground-truth sample (a recorder that came late starts later)."""
        return float(self.t_truth[0]) if len(self.t_truth) else 0.0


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

        t_truth, c, v, gap = cols(self.truth, 4)
        t_feat, c_m, v_m, contact = cols(self.features, 4)
        t_tilt, alpha = cols(self.tilt, 2)
        rows = sorted(self.command, key=lambda r: r[0])
        t_cmd = np.array([r[0] for r in rows])
        q = np.array([r[1] for r in rows]) if rows else np.zeros((0, 0))
        return BottleSeries(t_truth, c, v, gap, t_feat, c_m, v_m, contact.astype(bool), t_tilt,
                            alpha, t_cmd, q, sorted(self.ddmpc_status, key=lambda r: r["t"]),
                            dict(self.counts), sorted(self.fault_events))


def series_from_bag(bag: str | Path, info=None) -> BottleSeries:
    """The run's series from its bag, in one pass (``info``: a
    :class:`~tactile_servo.analysis.BagInfo` to fill on the way)."""
    from tactile_servo.analysis import DIAGNOSTICS_TOPIC, BagInfo, decoded_messages
    from tactile_servo.ros.messages import from_time, read_features_message

    info = BagInfo() if info is None else info
    rec = SeriesRecorder()
    rec.counts = info.counts
    wanted = {TRUTH_TOPIC, FEATURES_TOPIC, TILT_TOPIC, COMMAND_TOPIC, DDMPC_STATUS_TOPIC,
              DIAGNOSTICS_TOPIC}
    for topic, msg in decoded_messages(bag, wanted, info):
        t = from_time(msg.header.stamp)
        if topic == FEATURES_TOPIC:
            f = read_features_message(msg)
            rec.features.append((f.stamp_s, f.position_m, f.velocity_m_s, f.in_contact))
        elif topic == TRUTH_TOPIC:
            p = msg.pose.pose.position
            rec.truth.append((t, p.x, msg.twist.twist.linear.x, p.z))
        elif topic == TILT_TOPIC:
            rec.tilt.append((t, msg.position[0]))
        elif topic == COMMAND_TOPIC:
            rec.command.append((t, list(msg.position)))
        elif topic == DIAGNOSTICS_TOPIC:
            for status in msg.status:
                v = {kv.key: kv.value for kv in status.values}
                if status.name.endswith(FAULTS_SUFFIX):
                    rec.fault_events.append((float(v["time_s"]), v["kind"], v["edge"]))
        else:
            values = {kv.key: kv.value for kv in msg.status[0].values}
            values["t"] = t
            rec.ddmpc_status.append(values)
    rec.fault_events += [(e["sim_time_s"], f"{e['node']} {e['event']}", "event")
                         for e in info.process_faults]
    return rec.series()


@dataclass(frozen=True)
class VelocityNoise:
    """How usable the tactile velocity is (paper 000, section II-C, Fig. 4), over the samples in
    contact: RMS of the true velocity; RMS error of the raw first difference, eq. (2); RMS of
    the noise that passes the FIR (the filtered measured velocity minus the same filter applied
    to the true velocity, so that the filter's delay is not counted)."""

    samples: int
    true_rms_m_s: float
    raw_error_rms_m_s: float
    fir_noise_rms_m_s: float
    # the samples, for a Fig. 4-like plot: feature stamps [s] and velocities [m/s]
    t: np.ndarray = field(repr=False)
    v_true: np.ndarray = field(repr=False)
    v_raw: np.ndarray = field(repr=False)
    v_fir: np.ndarray = field(repr=False)

    @property
    def raw_ratio(self) -> float:
        return self.raw_error_rms_m_s / self.true_rms_m_s

    @property
    def fir_ratio(self) -> float:
        return self.fir_noise_rms_m_s / self.true_rms_m_s


def velocity_noise(s: BottleSeries, fir_order: int = 31, cutoff_hz: float = 10.0,
                   rate_hz: float = 300.0, start_s: float = 1.0) -> VelocityNoise:
    """:class:`VelocityNoise` of a run: raw differences of the measured contact position at its
    stamps, the true velocity interpolated to their midpoints, both through the same causal FIR
    (:func:`~tactile_servo.core.features.fir_lowpass`, the features' filter); stretches in
    contact only, each from ``fir_order`` samples after it starts and after ``start_s``."""
    from tactile_servo.core.features import fir_lowpass

    taps = fir_lowpass(fir_order, cutoff_hz, rate_hz)
    keep = s.in_contact & np.isfinite(s.c_meas)
    t_all, c_all = s.t_features, s.c_meas
    ts, vt, vr, vf = [], [], [], []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):  # each stretch in contact: [a, b)
        t, c = t_all[a:b], c_all[a:b]
        if len(t) < fir_order + 2:
            continue
        raw = np.diff(c) / np.diff(t)
        mid = 0.5 * (t[1:] + t[:-1])
        true = np.interp(mid, s.t_truth, s.v_true)
        fir_raw = np.convolve(raw, taps)[:len(raw)]
        fir_true = np.convolve(true, taps)[:len(true)]
        use = (np.arange(len(raw)) >= fir_order) & (mid >= start_s)
        ts.append(mid[use]); vt.append(true[use]); vr.append(raw[use])
        vf.append(np.stack([fir_raw[use], fir_true[use]]))
    if not ts:
        raise ValueError("no stretch in contact long enough for the filter")
    t, true, raw = np.concatenate(ts), np.concatenate(vt), np.concatenate(vr)
    fir_raw, fir_true = np.concatenate(vf, axis=1)

    def rms(x):
        return float(np.sqrt(np.mean(np.square(x))))

    return VelocityNoise(len(t), rms(true), rms(raw - true), rms(fir_raw - fir_true), t, true,
                         raw, fir_raw)


def plot_velocity_noise(vn: VelocityNoise, path: Path, title: str = "") -> None:
    """Fig. 4-like: the tactile velocity from raw differences, after the FIR, and the truth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4), constrained_layout=True)
    ax.plot(vn.t, 1e3 * vn.v_raw, color="0.75", lw=0.6,
            label=f"raw difference, eq. (2) (error {vn.raw_ratio:.2f} x signal RMS)")
    ax.plot(vn.t, 1e3 * vn.v_fir, "C0", lw=1.2,
            label=f"FIR (noise passed: {vn.fir_ratio:.2f} x signal RMS)")
    ax.plot(vn.t, 1e3 * vn.v_true, "k", lw=1.5, label="ground truth")
    lim = 4e3 * max(np.percentile(np.abs(vn.v_true), 99), 1e-6)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("dc/dt [mm/s]")
    ax.set_title(title or "tactile velocity on a rolling bottle (Fig. 4-like)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.savefig(path, dpi=100)
    plt.close(fig)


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
        if r["ok"] != "true":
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
    node, _, key = name.partition(".")
    value = (overrides or {}).get(node, {}).get(key, exp.param(name)) if name else None
    if value is None:
        from tactile_servo.core.config import ConfigError

        raise ConfigError(f"{exp.path}: experiment.analysis.reference_param", name,
                          "node.param of a parameter this file sets")
    return float(value)


def disturbance_times(exp: Experiment) -> list[float]:
    return [float(t) for t in exp.param(f"{exp.run.simulator}.sim.world.disturbance.times_s",
                                        [])]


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
                        disturbance_times_s=disturbance_times(exp), duration_s=duration_s,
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


def report_figures(s: BottleSeries, exp: Experiment, seed: int, out: Path,
                   overrides: dict | None = None) -> None:
    """The report's figures beyond :func:`plot` (``tactile-servo analyze`` and the graph
    runner; not made for every in-process sweep run): ``velocity_noise.png`` (Fig. 4-like,
    with the run's FIR) and, for a DDMPC run, ``ddmpc_status.png`` (the solver over time)."""
    from tactile_servo.pipeline import TactileFeaturesParams

    v = exp.config("tactile_features", TactileFeaturesParams, sets=overrides).velocity
    try:
        vn = velocity_noise(s, v.fir_order, v.fir_cutoff_hz, v.nominal_rate_hz)
    except ValueError:
        vn = None  # never long enough in contact for the filter: no figure
    if vn is not None:
        plot_velocity_noise(vn, out / "velocity_noise.png",
                            f"{exp.name}, seed {seed}: tactile velocity (Fig. 4-like)")
    if s.ddmpc_status:
        plot_ddmpc_status(s.ddmpc_status, out / "ddmpc_status.png", f"{exp.name}, seed {seed}")


def plot_ddmpc_status(rows: list[dict], path: Path, title: str) -> None:
    """The DDMPC's solver per control instant: solve time, iterations, and the instants whose
    step was not a solution (by status)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([r["t"] for r in rows])
    fig, axes = plt.subplots(3, 1, figsize=(11, 6), sharex=True, constrained_layout=True)
    axes[0].plot(t, [float(r["solve_time_ms"]) for r in rows], "C0.", ms=2)
    axes[0].set_ylabel("solve time [ms]")
    axes[1].plot(t, [int(r["iterations"]) for r in rows], "C2.", ms=2)
    axes[1].set_ylabel("iterations")
    statuses = sorted({r["status"] for r in rows})
    level = {name: i for i, name in enumerate(statuses)}
    ok = np.array([r["ok"] == "true" for r in rows])
    y = np.array([level[r["status"]] for r in rows])
    axes[2].plot(t[ok], y[ok], "C0|", ms=6, label="solution")
    axes[2].plot(t[~ok], y[~ok], "C3|", ms=8, label="fallback")
    axes[2].set_yticks(range(len(statuses)), statuses, fontsize=7)
    axes[2].set_ylabel("status")
    axes[2].set_xlabel("sim time [s]")
    axes[2].legend(fontsize=8, loc="upper right")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title(f"{title}: DDMPC solver status")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot(s: BottleSeries, exp: Experiment, seed: int, out: Path,
         overrides: dict | None = None) -> None:
    """``run.png``, Figs. 7-9-like: position error, velocity, alpha, joint commands over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tactile_servo.core.robot import ARM_JOINT_NAMES

    ref = reference(exp, overrides)
    pushes = disturbance_times(exp)
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True, constrained_layout=True)
    ax = axes[0]
    if len(s.t_features):
        ax.plot(s.t_features, 1e3 * (s.c_meas - ref), "C1-", lw=0.6,
                label="measured e_c (features)")
    ax.plot(s.t_truth, 1e3 * (s.c_true - ref), "k-", lw=1.5, label="true e_c")
    ax.set_ylabel("position error [mm]")
    ax = axes[1]
    if len(s.t_features):
        ax.plot(s.t_features, s.v_meas, "C1-", lw=0.6, label="measured dc/dt")
    ax.plot(s.t_truth, s.v_true, "k-", lw=1.5, label="true dc/dt")
    ax.set_ylabel("velocity [m/s]")
    ax = axes[2]
    ax.plot(s.t_tilt, np.degrees(s.alpha), "C0-", lw=0.8, label="alpha command")
    ax.set_ylabel("alpha [deg]")
    ax = axes[3]
    for i, name in enumerate(ARM_JOINT_NAMES[:5]):  # the wrist is held
        if s.q_command.ndim == 2 and s.q_command.shape[1] > i:
            ax.plot(s.t_command, s.q_command[:, i], lw=0.8, label=name)
    ax.set_ylabel("joint command [rad]")
    ax.set_xlabel("sim time [s]")
    spans = fault_spans(s)
    for ax in axes:
        for t in pushes:
            ax.axvline(t, color="0.6", ls="--", lw=0.8)
        for start, end, _ in spans:
            ax.axvspan(start, max(end, start + 0.02), color="C3", alpha=0.15, lw=0)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    for start, _, kind in spans:
        axes[0].annotate(kind, (start, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                         color="C3", va="top", rotation=90)
    faults = ", shaded: injected faults" if spans else ""
    axes[0].set_title(f"{exp.name}, seed {seed} (dashed: pushes{faults})")
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "run.png", dpi=100)
    plt.close(fig)
