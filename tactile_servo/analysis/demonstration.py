"""A teach run's demonstration (paper 001): the pressure images of the teacher's traverse, with
the stages' measured poses as the taught ones (no ROS). ``s`` is a run's
:class:`~tactile_servo.analysis.pad.PadSeries`."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from tactile_servo.core.errors import InputError
from tactile_servo.core.pad.jacobian_servo import Demonstration
from tactile_servo.core.pad.ncc import normalized_cross_correlation
from tactile_servo.core.pad.teach_motion import TeachMotion
from tactile_servo.spec.experiment import Experiment
from tactile_servo.spec.pad_nodes import PadTeacherParams

__all__ = ["teach_window", "teach_frames", "cut_demonstration", "self_similarity"]


def teach_window(s, exp: Experiment, overrides: dict) -> tuple[float, float]:
    """The traverse in sim time: the teacher's motion starts at the first frame."""
    teacher = exp.run.demonstration.teacher
    motion = TeachMotion(exp.config(teacher, PadTeacherParams, sets=overrides).motion)
    return motion.traverse_window(float(s.t_image[0]) if len(s.t_image) else 0.0)


def teach_frames(s, exp: Experiment, overrides: dict) -> np.ndarray:
    """The indices of the images of the traverse (the teach run's steps)."""
    start, end = teach_window(s, exp, overrides)
    return np.flatnonzero((s.t_image > start + 1e-9) & (s.t_image <= end + 1e-9))


def cut_demonstration(exp: Experiment, overrides: dict, s, source: str, target: Path) -> dict:
    """A teach run's demonstration (the traverse's frames, their measured joint positions as
    the taught poses), written to ``target``."""
    frames = teach_frames(s, exp, overrides)
    if frames.size < 2:
        start, end = teach_window(s, exp, overrides)
        raise InputError(f"{exp.path}: the teach run", f"it recorded {frames.size} frames in "
                         f"its traverse window ({start:g}, {end:g}) s: run it for at least "
                         f"{end:g} s of sim time")
    t = s.t_image[frames]
    index = np.searchsorted(s.t_joints, t)
    if np.any(index >= len(s.t_joints)) or not np.allclose(s.t_joints[index], t, atol=1e-9):
        raise ValueError("joint states missing for some of the teach frames")
    rate = float(np.round(1.0 / np.median(np.diff(t)), 6))
    demo = Demonstration(s.images[frames], rate, source, s.q[index])
    demo.save(target)
    return {"file": str(target.resolve()), "steps": demo.steps, "rate_hz": rate,
            "source": source}


def self_similarity(demo: Demonstration, threshold: float = 0.9, far_m: float = 0.010,
                    every: int = 20) -> dict:
    """How discriminative NCC matching is on a demonstration: for every ``every``-th step, how
    many of the following steps in a row still match it (NCC >= ``threshold``), and whether a
    step more than ``far_m`` away along y matches it (an alias). The taught joints' y is the
    face's along the path (the teach run holds roll at zero)."""
    y = demo.taught_poses[:, 0]
    run_lengths, aliased, sampled = [], 0, list(range(0, demo.steps, every))
    for k in sampled:
        n = 0
        while k + n + 1 < demo.steps and normalized_cross_correlation(
                demo.images[k], demo.images[k + n + 1]) >= threshold:
            n += 1
        run_lengths.append(n)
        far = np.flatnonzero(np.abs(y - y[k]) > far_m)
        if any(normalized_cross_correlation(demo.images[k], demo.images[j]) >= threshold
               for j in far):
            aliased += 1
    return {"sampled": len(sampled), "next_matching_median": float(np.median(run_lengths)),
            "next_matching_range": [int(min(run_lengths)), int(max(run_lengths))],
            "aliased": aliased}
