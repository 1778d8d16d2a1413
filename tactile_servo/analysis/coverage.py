"""What a bag that ends early can and cannot say: its outcomes past the end are unknown.

A recording cut short (a recorder or a machine that died) covers the run up to its last
sample. Whatever the run did later is not in it: a bottle or a ball that did not fall up to
there may still fall, a pad that had not matched every step may still do so, a push whose
settling window reaches past the end may still leave the band. :func:`mark_unknown` turns each
such outcome into ``None`` and says why in ``metrics["unknown"]`` (outcome -> reason); what the
bag does decide (a fall, a completion, a push settled inside the bag) stays. Time-based
metrics are scored over the covered span in the first place (the caller scores with the span
as the duration), so time on the skin never exceeds what the bag covers. No ROS.
"""
from __future__ import annotations

__all__ = ["UNKNOWN", "PUSH_OUTCOMES", "mark_unknown", "mark_timing_unknown"]

UNKNOWN = "unknown"  # the metrics' key: outcome -> why the bag cannot decide it
# per-push outcomes (one entry per push, in push order)
PUSH_OUTCOMES = ("settling_time_s", "overshoot_m")


def mark_unknown(metrics: dict, end_s: float, asked_s: float) -> dict:
    """``metrics`` with the outcomes a bag ending at sim time ``end_s`` of the ``asked_s``
    the run was asked for cannot decide set to None, each with its reason under
    :data:`UNKNOWN` (modified in place and returned)."""
    why = f"the bag ends at sim time {end_s:.3f} s of {asked_s:g} s"
    unknown: dict[str, str] = {}
    fell = None
    for key in ("bottle_fell", "fell"):
        if key in metrics:
            fell = metrics[key]
            if fell is False:
                metrics[key] = None
                unknown[key] = f"{why}: no fall up to there"
    if metrics.get("completed") is False:
        metrics["completed"] = None
        unknown["completed"] = (f"{why}: {metrics.get('steps_matched', 0)} of "
                                f"{metrics.get('steps_total', '?')} steps matched up to there")
    if fell is not True:  # after a fall every later push is decided: never settled
        pushes = list(metrics.get("disturbance_times_s") or [])
        window_ends = pushes[1:] + [asked_s]
        for key in PUSH_OUTCOMES:
            values = metrics.get(key)
            if not isinstance(values, list):
                continue
            for i, (push, window_end) in enumerate(zip(pushes, window_ends)):
                if i < len(values) and window_end > end_s:
                    values[i] = None
                    unknown[f"{key}[{i}]"] = (f"{why}: the push at {push:g} s is judged up to "
                                              f"{window_end:g} s")
    if unknown:
        metrics.setdefault(UNKNOWN, {}).update(unknown)
    return metrics


def mark_timing_unknown(metrics: dict, why: str) -> dict:
    """``metrics`` with every per-push outcome unknown for ``why`` (stamps out of order: when
    each sample happened is not known, so neither is when the body settled); a fall or a
    completion reads the samples' values, not their order, and stays."""
    for key in PUSH_OUTCOMES:
        values = metrics.get(key)
        if isinstance(values, list):
            for i in range(len(values)):
                values[i] = None
                metrics.setdefault(UNKNOWN, {}).setdefault(f"{key}[{i}]", why)
    return metrics
