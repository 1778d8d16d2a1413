"""Closed-loop metrics of a two-dimensional balancing run, from ground truth and commands (no
ROS). The bottle's definitions (:mod:`tactile_servo.core.bottle.metrics`) in two coordinates:

* on skin: the ball touches the forearm (|gap| < ``gap_tolerance_m``) with its contact point on
  the skinned face (0 <= c <= ``forearm_length_m``, |l| <= ``half_width_m``); ``fell`` once it
  is not (off the end or either edge), ``time_on_skin_s`` the time until then;
* ``rms_position_error_m``, ``max_abs_position_error_m``: of the distance
  ``|(c - c_ref, l - l_ref)|`` from the set point while on skin (the bottle's names, in the
  plane); ``rms_along_m`` / ``rms_across_m`` per axis;
* ``command_total_variation_rad``: ``sum |alpha_k - alpha_k-1| + |beta_k - beta_k-1|`` (pitch
  and roll), and each axis alone; ``..._common_rate_rad`` the same on 50 Hz zero-order-hold
  samples (controllers at different rates compared on the same samples);
* ``settling_time_s`` per push: until the distance enters and stays within ``settling_band_m``
  up to the next push (None if never, or if the ball fell in that window).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from tactile_servo.core.bottle.metrics import settling_times, total_variation_at_rate

__all__ = ["BallMetrics", "compute_ball_metrics"]


@dataclass
class BallMetrics:
    controller: str
    seed: int
    duration_s: float
    fell: bool
    time_on_skin_s: float
    rms_position_error_m: float
    max_abs_position_error_m: float
    rms_along_m: float
    rms_across_m: float
    command_total_variation_rad: float
    pitch_total_variation_rad: float
    roll_total_variation_rad: float
    command_total_variation_common_rate_rad: float
    settling_time_s: list[float | None]
    disturbance_times_s: list[float]
    realtime_factor: float

    def to_dict(self) -> dict:
        return asdict(self)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if len(x) else float("nan")


def compute_ball_metrics(*, controller: str, seed: int, t: np.ndarray, c_true: np.ndarray,
                         l_true: np.ndarray, gap: np.ndarray, t_cmd: np.ndarray,
                         alpha: np.ndarray, roll: np.ndarray, reference_m: float,
                         reference_lateral_m: float, disturbance_times_s: list[float],
                         duration_s: float, wall_time_s: float, settling_band_m: float = 0.005,
                         gap_tolerance_m: float = 0.005, forearm_length_m: float = 0.27,
                         half_width_m: float = 0.04, settling_dwell_s: float = 0.1,
                         common_rate_hz: float = 50.0) -> BallMetrics:
    t, c, lat, gap = (np.asarray(a, dtype=float) for a in (t, c_true, l_true, gap))
    on = ((np.abs(gap) < gap_tolerance_m) & (c >= 0.0) & (c <= forearm_length_m)
          & (np.abs(lat) <= half_width_m))
    fell = not bool(on.all())
    first_off = int(np.argmin(on)) if fell else len(t)
    time_on = float(t[first_off] - t[0]) if fell and len(t) else float(duration_s)
    ex, ey = c - reference_m, lat - reference_lateral_m
    dist = np.hypot(ex, ey)
    kept = slice(0, first_off)
    alpha, roll, t_cmd = (np.asarray(a, dtype=float) for a in (alpha, roll, t_cmd))
    tv_pitch = float(np.abs(np.diff(alpha)).sum())
    tv_roll = float(np.abs(np.diff(roll)).sum())
    common = (total_variation_at_rate(t_cmd, alpha, common_rate_hz)
              + total_variation_at_rate(t_cmd, roll, common_rate_hz))
    settling = settling_times(t, dist, disturbance_times_s, first_off, settling_band_m,
                              settling_dwell_s, duration_s)
    return BallMetrics(controller, int(seed), float(duration_s), fell, time_on,
                       _rms(dist[kept]), float(dist[kept].max()) if first_off else float("nan"),
                       _rms(ex[kept]), _rms(ey[kept]), tv_pitch + tv_roll, tv_pitch, tv_roll,
                       common, settling, list(disturbance_times_s),
                       float(duration_s / wall_time_s) if wall_time_s > 0 else float("nan"))
