"""What the sweeps and the tuners minimise: one score per parameter point over its runs."""
from __future__ import annotations

import numpy as np

__all__ = ["objective", "pad_objective", "fell", "EFFORT_SCALE_RAD_S", "ERROR_SCALE_M"]


def fell(metrics: dict) -> bool:
    """Whether a balancing run lost its body: the bottle's ``bottle_fell``, the ball's
    ``fell``; a run whose bag cannot tell (None: it ends early) did not keep it either."""
    key = "bottle_fell" if "bottle_fell" in metrics else "fell"
    return metrics[key] is not False


# the effort term's scale: the command's total variation (at the common 50 Hz) per second of
# run; with effort_weight 1, 0.1 rad/s of it weighs as much as 10 mm of RMS position error
EFFORT_SCALE_RAD_S = 1.0
ERROR_SCALE_M = 0.1


def objective(rows: list[dict], effort_weight: float = 0.0) -> float:
    """A parameter point's score over its runs, lower is better: the number of falls (and failed
    runs) first; among equal counts, how soon the fallen runs fell (the mean share of their
    duration off the skin, weight 0.5), then the kept runs' quality (weight 0.4999, capped
    below 1): their mean RMS position error over ``ERROR_SCALE_M`` and, with ``effort_weight``
    > 0, the command's effort (total variation at 50 Hz per second over
    ``EFFORT_SCALE_RAD_S``) weighted so, averaged with the error by weight. So a controller
    that drops the bottle in every run is still ranked: the longer it keeps it, the better
    (before, every such point scored the same and the search had nothing to follow). With
    ``effort_weight`` 0 it is the position error alone."""
    if any(r["status"] == "ok" and "steps_total" in r["metrics"] for r in rows):
        return pad_objective(rows)

    def lost(r):
        return r["status"] != "ok" or fell(r["metrics"])

    falls = [r for r in rows if lost(r)]
    off = [1.0 if r["status"] != "ok" else
           1.0 - r["metrics"]["time_on_skin_s"] / max(r["metrics"]["duration_s"], 1e-9)
           for r in falls]
    kept = [r["metrics"] for r in rows if not lost(r)]
    soon = float(np.mean(off)) if off else 0.0
    quality = 1.0
    if kept:
        error = float(np.mean([m["rms_position_error_m"] for m in kept])) / ERROR_SCALE_M
        effort = float(np.mean([m["command_total_variation_common_rate_rad"]
                                / max(m["duration_s"], 1e-9) for m in kept])) \
            / EFFORT_SCALE_RAD_S if effort_weight > 0 else 0.0
        score = (error + effort_weight * effort) / (1.0 + effort_weight)
        quality = min(score, 1.0) if np.isfinite(score) else 1.0  # a NaN metric: the worst
    return len(falls) + 0.5 * soon + 0.4999 * quality


def pad_objective(rows: list[dict]) -> float:
    """Paper 001's servo, the same shape: the runs that did not match every step (and failed
    runs) first; among equal counts, the mean share of the steps they left unmatched (weight
    0.5), then, over the completed runs, the time to complete against the teach duration (up to
    2x) and the path error's RMS at the matches (up to 3 mm), equally weighted (weight 0.4999)."""
    def done(r):
        return r["status"] == "ok" and r["metrics"]["completed"]

    left = [r for r in rows if not done(r)]
    unmatched = [1.0 if r["status"] != "ok" else
                 1.0 - r["metrics"]["steps_matched"] / max(r["metrics"]["steps_total"], 1)
                 for r in left]
    quality = [0.5 * min(r["metrics"]["time_ratio"] / 2.0, 1.0)
               + 0.5 * min(r["metrics"]["path_error_m"]["rms"] / 0.003, 1.0)
               for r in rows if done(r)]
    share = float(np.mean(unmatched)) if unmatched else 0.0
    return len(left) + 0.5 * share + 0.4999 * (float(np.mean(quality)) if quality else 1.0)
