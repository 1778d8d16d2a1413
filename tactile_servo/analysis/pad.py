"""The pad scenario (paper 001) read back: series and metrics.

Series come from a bag (:func:`series_from_bag`, decoded with the project's codecs) or from the
in-process driver (:class:`PadSeriesRecorder`); :func:`score` takes either. Figures:
:mod:`tactile_servo.analysis.pad_plots`; a teach run's demonstration:
:mod:`tactile_servo.analysis.demonstration`. Poses
are the pad face's (y, z, roll) by forward kinematics of the joint positions
(:class:`tactile_servo.core.pad.pad_ik.PadIk`), the taught ones included: the demonstration keeps
the stages' measured positions of the teach run.

Metrics of a servo run (``metrics.json``):

* ``steps_total``, ``steps_matched``, ``failed_step`` (null when all matched), ``final_status``;
* ``time_to_complete_s``: from the first image to the one that matched the last step (null if
  not complete); ``teach_duration_s`` = steps / demonstration rate, and their ratio;
* ``ncc_at_switch``: min and median of the NCC at which steps were matched;
* ``path_error_m``: at each match, the face's y-z distance from the taught pose of the step it
  matched (max, RMS); ``path_roll_error_rad`` the same for roll (max);
* ``max_contact_force_n``: the largest total contact force (ground truth).

A teach run (``experiment.demonstration.enabled``) instead reports its steps and duration.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tactile_servo.analysis.demonstration import teach_frames
from tactile_servo.analysis.recording import BagInfo, decoded_messages
from tactile_servo.core.pad.jacobian_servo import Demonstration
from tactile_servo.core.pad.pad_ik import PadIk, PadIkConfig
from tactile_servo.core.robot import pad_urdf_path
from tactile_servo.ros import topics
from tactile_servo.spec.experiment import Experiment
from tactile_servo.spec.pad_nodes import JacobianServoParams, load_demonstration

__all__ = ["PadSeries", "PadSeriesRecorder", "series_from_bag", "score", "poses",
           "demonstration", "STEPS_FILE", "HALTS", "StepsTable", "read_steps", "ncc_threshold"]

IMAGE_TOPIC = topics.absolute(topics.PAD_IMAGE)
JOINTS_TOPIC = topics.absolute(topics.JOINT_STATES)
CONTACT_TOPIC = topics.absolute(topics.PAD_CONTACT)
TWIST_TOPIC = topics.absolute(topics.PAD_TWIST)
STATUS_TOPIC = topics.absolute(topics.JACOBIAN_STATUS)
STEPS_FILE = "steps.csv"  # a servo run's step index and NCC per image (the plots write it)
# the servo's statuses that stop the pad (the run's end, or a safety stop)
HALTS = ("COMPLETE", "FAILED", "FORCE_LIMIT", "BAD_INPUT", "BAD_JACOBIAN")


@dataclass(frozen=True)
class StepsTable:
    """A servo run's ``steps.csv``: per image, its time [s], the desired step, the NCC with it
    and the servo's status; ``halt`` the row where the servo stopped the pad (None: never)."""

    t: np.ndarray
    step: np.ndarray
    ncc: np.ndarray
    status: list[str]

    @property
    def halt(self) -> int | None:
        return next((i for i, s in enumerate(self.status) if s in HALTS), None)


def read_steps(folder: Path) -> StepsTable | None:
    """The run folder's steps table (None: the run wrote none)."""
    file = Path(folder) / STEPS_FILE
    if not file.is_file():
        return None
    rows = [line.split(",") for line in file.read_text().splitlines()[1:] if line]
    return StepsTable(np.array([float(r[0]) for r in rows]), np.array([int(r[1]) for r in rows]),
                      np.array([float(r[2]) for r in rows]), [r[3] for r in rows])


@dataclass
class PadSeries:
    """A run's time series, each sorted by its header stamps (sim time)."""

    t_image: np.ndarray
    images: np.ndarray  # (k, rows, cols) kPa
    t_joints: np.ndarray
    q: np.ndarray  # (k, 3) measured joint positions
    t_contact: np.ndarray
    force_n: np.ndarray  # total contact force (ground truth)
    t_twist: np.ndarray
    velocity: np.ndarray  # (k, 3) commanded pad velocity
    status: list[dict] = field(default_factory=list)  # per image, with "t"
    message_counts: dict[str, int] = field(default_factory=dict)

    @property
    def end_s(self) -> float:
        return float(self.t_joints[-1]) if len(self.t_joints) else 0.0

    @property
    def start_s(self) -> float:
        return float(self.t_joints[0]) if len(self.t_joints) else 0.0


class PadSeriesRecorder:
    """Collects a run's samples as they happen (the in-process loop; the bag reader)."""

    def __init__(self):
        self.images: list[tuple] = []
        self.joints: list[tuple] = []
        self.contact: list[tuple] = []
        self.twist: list[tuple] = []
        self.status: list[dict] = []
        self.counts: dict[str, int] = {}

    def series(self) -> PadSeries:
        def sort(rows):
            return sorted(rows, key=lambda r: r[0])  # stable: ties keep arrival order

        def arrays(rows, width):
            rows = sort(rows)
            t = np.array([r[0] for r in rows])
            values = np.array([r[1] for r in rows]) if rows else np.zeros((0,) + width)
            return t, values

        t_img, images = arrays(self.images, (0, 0))
        t_q, q = arrays(self.joints, (3,))
        t_f, f = arrays(self.contact, ())
        t_v, v = arrays(self.twist, (3,))
        return PadSeries(t_img, images, t_q, q, t_f, f, t_v, v,
                         sorted(self.status, key=lambda r: r["t"]), dict(self.counts))


def series_from_bag(bag: str | Path, info: BagInfo | None = None) -> PadSeries:
    """The run's series from its bag, in one pass (``info``: a :class:`BagInfo` to fill on the
    way)."""
    # the ROS message packages (the ros extra): scoring in process needs none of them
    from tactile_servo.ros.codecs import from_time, image_to_array, read_jacobian_status

    info = BagInfo() if info is None else info
    rec = PadSeriesRecorder()
    rec.counts = info.counts
    wanted = {IMAGE_TOPIC, JOINTS_TOPIC, CONTACT_TOPIC, TWIST_TOPIC, STATUS_TOPIC}
    for topic, msg in decoded_messages(bag, wanted, info):
        if topic == STATUS_TOPIC:  # a numeric record: its stamp is its element 0
            rec.status.append(read_jacobian_status(msg))
            continue
        t = from_time(msg.header.stamp)
        if topic == IMAGE_TOPIC:
            rec.images.append((t, image_to_array(msg).copy()))
        elif topic == JOINTS_TOPIC:
            rec.joints.append((t, list(msg.position)))
        elif topic == CONTACT_TOPIC:
            rec.contact.append((t, msg.wrench.force.z))
        elif topic == TWIST_TOPIC:
            tw = msg.twist
            rec.twist.append((t, [tw.linear.y, tw.linear.z, tw.angular.x]))
    return rec.series()


@functools.lru_cache(maxsize=1)
def _pad_ik() -> PadIk:
    """The pad's kinematics, loaded once (score and plot ask for poses several times)."""
    return PadIk(pad_urdf_path(), PadIkConfig())


def poses(q: np.ndarray) -> np.ndarray:
    """The pad face's (y, z, roll) for joint positions ``q`` (k, 3)."""
    ik = _pad_ik()
    return np.array([ik.pose(row) for row in np.atleast_2d(q)]) if len(q) else np.zeros((0, 3))


def demonstration_path(exp: Experiment, overrides: dict) -> str:
    """The demonstration the servo ran on (its parameter, after the run's overrides)."""
    return exp.config("jacobian_servo", JacobianServoParams, sets=overrides).demonstration_file


def ncc_threshold(exp: Experiment, overrides: dict | None = None) -> float:
    """The NCC at which the run's servo switches to the next step."""
    return float(exp.config("jacobian_servo", JacobianServoParams,
                            sets=overrides).servo.sequencer.ncc_threshold)


def demonstration(exp: Experiment, overrides: dict) -> Demonstration:
    """The demonstration the servo ran on, loaded."""
    return load_demonstration(demonstration_path(exp, overrides))


def _force_stats(s: PadSeries) -> float | None:
    return float(s.force_n.max()) if len(s.force_n) else None


def score(s: PadSeries, exp: Experiment, *, seed: int, duration_s: float, wall_time_s: float,
          overrides: dict | None = None) -> dict:
    overrides = overrides or {}
    base = {"experiment": exp.name, "controller": exp.run.controller, "seed": seed,
            "duration_s": duration_s,
            "realtime_factor": duration_s / wall_time_s if wall_time_s > 0 else None,
            "max_contact_force_n": _force_stats(s), "message_counts": s.message_counts}
    if exp.run.demonstration.enabled:
        frames = teach_frames(s, exp, overrides)
        rate = 1.0 / float(np.median(np.diff(s.t_image))) if len(s.t_image) > 1 else math.nan
        return {**base, "teach_steps": int(frames.size), "teach_duration_s": frames.size / rate}
    demo = demonstration(exp, overrides)
    steps = np.array([int(r["step"]) for r in s.status])
    status = [r["status"] for r in s.status]
    ncc = np.array([float(r["ncc"]) for r in s.status])
    t = np.array([r["t"] for r in s.status])
    switch = np.flatnonzero(np.diff(steps, prepend=0) > 0) if len(steps) else steps
    complete = "COMPLETE" in status
    failed = [int(r["step"]) for r in s.status if r["status"] == "FAILED"]
    out = {**base, "steps_total": demo.steps,
           "steps_matched": int(steps.max()) if len(steps) else 0,
           "completed": complete, "final_status": status[-1] if status else None,
           "failed_step": failed[0] if failed else None,
           "teach_duration_s": demo.steps / demo.rate_hz}
    # how far along the taught path the servo got: the taught y of the last step it matched
    last = min(out["steps_matched"], demo.steps) - 1
    ends = poses(demo.taught_poses[[0, max(last, 0)]])
    out["tracked_y_m"] = float(ends[1, 0] - ends[0, 0]) if last >= 0 else 0.0
    out["time_to_complete_s"] = float(t[status.index("COMPLETE")] - t[0]) if complete else None
    out["time_ratio"] = (out["time_to_complete_s"] / out["teach_duration_s"]) if complete \
        else None
    out["ncc_at_switch"] = ({"min": float(ncc[switch].min()),
                             "median": float(np.median(ncc[switch]))} if switch.size else None)
    out["path_error_m"] = out["path_roll_error_rad"] = None
    if switch.size:
        index = np.clip(np.searchsorted(s.t_joints, t[switch]), 0, len(s.t_joints) - 1)
        measured = poses(s.q[index])
        taught = poses(demo.taught_poses[steps[switch] - 1])
        d = np.linalg.norm(measured[:, :2] - taught[:, :2], axis=1)
        out["path_error_m"] = {"max": float(d.max()), "rms": float(np.sqrt(np.mean(d**2)))}
        out["path_roll_error_rad"] = {"max": float(np.abs(measured[:, 2] - taught[:, 2]).max())}
    out["jacobian_updates"] = {k: sum(r["update"] == k for r in s.status)
                               for k in sorted({r["update"] for r in s.status})}
    return out
