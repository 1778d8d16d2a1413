"""The ball scenario (two-dimensional servoing beyond paper 000) read back and scored.

A ball run records the bottle's topics, the lateral coordinate and the roll command included,
so its series is :class:`tactile_servo.analysis.bottle.BottleSeries` read by the bottle's
reader; it is scored in two coordinates (:mod:`tactile_servo.core.ball.metrics`). Figures:
:mod:`tactile_servo.analysis.ball_plots`.
"""
from __future__ import annotations

import numpy as np

from tactile_servo.analysis.bottle import (BottleSeries, ddmpc_solver_stats, disturbance_times,
                                           reference, save_series, series_from_bag)
from tactile_servo.core.ball.metrics import compute_ball_metrics
from tactile_servo.spec.experiment import Experiment

__all__ = ["series_from_bag", "save_series", "score", "reference_lateral"]


def reference_lateral(exp: Experiment, overrides: dict | None = None) -> float:
    """The set point across the skin (``analysis.reference_lateral_param``; 0 if unnamed)."""
    name = exp.run.analysis.reference_lateral_param
    return float(exp.param(name, 0.0, overrides)) if name else 0.0


def score(s: BottleSeries, exp: Experiment, *, seed: int, duration_s: float,
          wall_time_s: float, overrides: dict | None = None) -> dict:
    ref, ref_l = reference(exp, overrides), reference_lateral(exp, overrides)
    roll = s.roll if len(s.roll) == len(s.alpha) else np.full(len(s.alpha), np.nan)
    m = compute_ball_metrics(
        controller=exp.run.controller, seed=seed, t=s.t_truth, c_true=s.c_true,
        l_true=s.l_true, gap=s.gap, t_cmd=s.t_tilt, alpha=s.alpha, roll=roll,
        reference_m=ref, reference_lateral_m=ref_l,
        disturbance_times_s=disturbance_times(exp, overrides), duration_s=duration_s,
        wall_time_s=wall_time_s, settling_band_m=exp.run.analysis.settling_band_m).to_dict()
    m["experiment"] = exp.name
    m["reference_m"] = ref
    m["reference_lateral_m"] = ref_l
    m["message_counts"] = s.message_counts
    if s.ddmpc_status:
        m["ddmpc"] = ddmpc_solver_stats(s.ddmpc_status)
    return m
