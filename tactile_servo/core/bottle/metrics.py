"""Closed-loop metrics of a balancing run, from ground truth and commands (no ROS).

All errors use the ground truth (never the noisy features). Definitions (also in the README):

* on skin: the bottle touches the forearm (|gap| < ``gap_tolerance_m``) with its contact line on
  the forearm (0 <= c <= ``forearm_length_m``); ``bottle_fell`` once it is not, and
  ``time_on_skin_s`` is the time until then (the whole run if it never fell);
* ``rms_position_error_m``, ``max_abs_position_error_m``: of ``c - c_ref`` while on skin;
* ``command_total_variation_rad``: ``sum |alpha_k - alpha_k-1|`` over the run;
* ``command_rms_rate_rad_s``: RMS of ``(alpha_k - alpha_k-1) / dt``;
* ``command_total_variation_common_rate_rad``: the total variation of ``alpha`` sampled (zero-order
  hold) at ``common_rate_hz`` (50 Hz: below every control rate used, a whole fraction of 250 and
  300 Hz), so that controllers running at different rates are compared on the same samples (one
  that holds its input at 125 Hz does not look gentler than one at 250 Hz for it);
* ``oscillation_rms_m``: RMS of ``c - c_ref`` in the quiet windows: from ``quiet_start_s`` on,
  leaving out ``quiet_after_push_s`` after each push (what remains is the controller's own
  oscillation and noise response, not its push recovery); NaN if no quiet sample is left;
* ``steady_error_m``: the mean of ``c - c_ref`` in the same quiet windows: a steady error (what
  a persistent forcing leaves with the paper's DDMPC), NaN without quiet samples;
* ``overshoot_m`` per push: how far ``c - c_ref`` swings past zero, to the opposite side of its
  first excursion after the push, before the next push (0 if it never crosses); null if the
  bottle fell in that window;
* ``settling_time_s`` per push: time from the push until ``|c - c_ref|`` enters and then stays
  within ``settling_band_m`` up to the next push (or the end); null if it never settles or is
  inside for less than ``settling_dwell_s`` (0.1 s) at the end of that window.
* ``excused_windows_s``: (start, end) spans where the bottle was taken off the skin on purpose
  (a lift fault, plus its landing): they do not count as a fall nor in the errors.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["RunMetrics", "compute_metrics", "total_variation_at_rate", "settling_times"]


@dataclass
class RunMetrics:
    controller: str
    seed: int
    duration_s: float
    bottle_fell: bool
    time_on_skin_s: float
    rms_position_error_m: float
    max_abs_position_error_m: float
    command_total_variation_rad: float
    command_rms_rate_rad_s: float
    realtime_factor: float
    settling_time_s: list[float | None]
    disturbance_times_s: list[float]
    command_total_variation_common_rate_rad: float = float("nan")
    oscillation_rms_m: float = float("nan")
    overshoot_m: list[float | None] = None
    steady_error_m: float = float("nan")

    def __post_init__(self):
        if self.overshoot_m is None:
            self.overshoot_m = []

    def to_dict(self) -> dict:
        return asdict(self)


def compute_metrics(*, controller: str, seed: int, t: np.ndarray, c_true: np.ndarray,
                    gap: np.ndarray, t_cmd: np.ndarray, alpha: np.ndarray, reference_m: float,
                    disturbance_times_s: list[float], duration_s: float, wall_time_s: float,
                    settling_band_m: float = 0.005, gap_tolerance_m: float = 0.005,
                    forearm_length_m: float = 0.27, settling_dwell_s: float = 0.1,
                    excused_windows_s: list[tuple[float, float]] = (),
                    common_rate_hz: float = 50.0, quiet_start_s: float = 1.0,
                    quiet_after_push_s: float = 3.0) -> RunMetrics:
    t, c_true, gap = (np.asarray(a, dtype=float) for a in (t, c_true, gap))
    excused = np.zeros(len(t), dtype=bool)
    for start, end in excused_windows_s:
        excused |= (t >= start) & (t < end)
    on = ((np.abs(gap) < gap_tolerance_m) & (c_true >= 0.0) & (c_true <= forearm_length_m)
          | excused)
    fell = not bool(on.all())
    first_off = int(np.argmin(on)) if fell else len(t)
    time_on = float(t[first_off] - t[0]) if fell and len(t) else float(duration_s)
    err = c_true[:first_off][~excused[:first_off]] - reference_m
    rms = float(np.sqrt(np.mean(err**2))) if len(err) else float("nan")
    max_abs = float(np.max(np.abs(err))) if len(err) else float("nan")
    alpha = np.asarray(alpha, dtype=float)
    t_cmd = np.asarray(t_cmd, dtype=float)
    d_alpha = np.diff(alpha)
    dt = np.diff(t_cmd)
    ok = dt > 0
    tv = float(np.abs(d_alpha).sum())
    rate = float(np.sqrt(np.mean((d_alpha[ok] / dt[ok]) ** 2))) if ok.any() else 0.0
    settling = settling_times(t, np.abs(c_true - reference_m), disturbance_times_s, first_off,
                              settling_band_m, settling_dwell_s, duration_s)
    ends = list(disturbance_times_s[1:]) + [t[-1] if len(t) else duration_s]
    kept = np.arange(len(t)) < first_off
    quiet = kept & ~excused & (t >= quiet_start_s)
    for push in disturbance_times_s:
        quiet &= ~((t >= push) & (t < push + quiet_after_push_s))
    e_quiet = c_true[quiet] - reference_m
    oscillation = float(np.sqrt(np.mean(e_quiet**2))) if len(e_quiet) else float("nan")
    steady = float(np.mean(e_quiet)) if len(e_quiet) else float("nan")
    overshoot: list[float | None] = []
    for start, end in zip(disturbance_times_s, ends):
        window = (t >= start) & (t <= end)
        if not window.any() or (fell and t[first_off] <= end):
            overshoot.append(None)
            continue
        overshoot.append(_overshoot(c_true[window] - reference_m))
    return RunMetrics(controller, int(seed), float(duration_s), fell, time_on, rms, max_abs, tv,
                      rate, float(duration_s / wall_time_s) if wall_time_s > 0 else float("nan"),
                      settling, list(disturbance_times_s),
                      total_variation_at_rate(t_cmd, alpha, common_rate_hz), oscillation,
                      overshoot, steady)


def settling_times(t: np.ndarray, error: np.ndarray, disturbance_times_s: list[float],
                   first_off: int, band: float, dwell_s: float,
                   duration_s: float) -> list[float | None]:
    """Per push: the time until ``error`` (a magnitude, per sample of ``t``) enters and stays
    within ``band`` up to the next push (or the end); None if it never settles, is inside for
    less than ``dwell_s`` at the end of that window, or the run fell (sample ``first_off``
    off the skin; ``len(t)``: never) before the window ended."""
    fell = first_off < len(t)
    settling: list[float | None] = []
    ends = list(disturbance_times_s[1:]) + [t[-1] if len(t) else duration_s]
    for start, end in zip(disturbance_times_s, ends):
        window = (t >= start) & (t <= end) & (np.arange(len(t)) < first_off)
        if not window.any() or (fell and t[first_off] <= end):
            settling.append(None)
            continue
        tw, ew = t[window], error[window]
        outside = np.flatnonzero(ew > band)
        if len(outside) == 0:
            settling.append(0.0)
        elif tw[-1] - tw[outside[-1]] < dwell_s:
            # still outside at the end of the window, or back inside only for its last moments
            settling.append(None)
        else:
            settling.append(float(tw[outside[-1] + 1] - start))
    return settling


def _overshoot(e: np.ndarray) -> float:
    """Largest swing of ``e`` past zero after its first large excursion (from the first sample
    at half its largest magnitude), to the other side; 0 if it never crosses."""
    if not np.any(e):
        return 0.0
    k0 = int(np.argmax(np.abs(e) >= 0.5 * np.abs(e).max()))
    side = np.sign(e[k0])
    crossed = np.flatnonzero(side * e[k0:] < 0.0)
    if not len(crossed):
        return 0.0
    return float(np.max(-side * e[k0 + crossed[0]:]))


def total_variation_at_rate(t: np.ndarray, alpha: np.ndarray, rate_hz: float) -> float:
    """``sum |a(t_j) - a(t_j-1)|`` of ``alpha`` held between its stamps ``t`` and sampled at
    ``rate_hz`` from the first stamp on."""
    t, alpha = np.asarray(t, dtype=float), np.asarray(alpha, dtype=float)
    if len(t) < 2:
        return 0.0
    grid = np.arange(t[0], t[-1] + 0.5 / rate_hz, 1.0 / rate_hz)
    held = alpha[np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 1)]
    return float(np.abs(np.diff(held)).sum())
