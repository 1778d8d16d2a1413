"""Which analysis reads and scores a run: the one its experiment names (``analysis.module``).

Each paper's analysis gives

* ``series_from_bag(bag, info)``: the run's time series, read from a recorded bag with the
  project's message codecs, filling a :class:`~tactile_servo.analysis.recording.BagInfo`;
* ``score(series, exp, seed=, duration_s=, wall_time_s=, overrides=)``: ``metrics.json``'s
  dict (``overrides``: the run's parameter overrides per node, so that a ``--set`` is scored as
  it ran);
* ``plot(series, exp, seed, out_dir, overrides)``: the run's figures;
* optionally ``report_figures(series, exp, seed, out_dir, overrides)``: more figures for the
  report of ``tactile-servo analyze`` (:mod:`tactile_servo.analysis.report`);
* optionally ``save_series(series, out_dir)``: what an in-process run, which has no bag, leaves
  of its series for the figures drawn later (a comparison's).

The in-process driver builds the same series without a bag, so both drivers are scored by the
same code (:func:`analyse_series`).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from tactile_servo.analysis import ball, ball_plots, bottle, bottle_plots, pad, pad_plots
from tactile_servo.spec.experiment import Experiment

__all__ = ["Analysis", "ANALYSES", "analysis_of", "analyse_series"]


@dataclass(frozen=True)
class Analysis:
    series_from_bag: Callable
    score: Callable[..., dict]
    plot: Callable[..., object]  # returns what run.png drew
    report_figures: Callable[..., None] | None = None
    save_series: Callable[..., None] | None = None


# experiment.analysis.module -> its analysis
ANALYSES: dict[str, Analysis] = {
    "bottle": Analysis(bottle.series_from_bag, bottle.score, bottle_plots.plot,
                       bottle_plots.report_figures, bottle.save_series),
    "ball": Analysis(ball.series_from_bag, ball.score, ball_plots.plot,
                     save_series=ball.save_series),
    "pad": Analysis(pad.series_from_bag, pad.score, pad_plots.plot),
}


def analysis_of(exp: Experiment) -> Analysis:
    return ANALYSES[exp.run.analysis.module]


def analyse_series(series, exp: Experiment, out: Path | None, *, seed: int, duration_s: float,
                   wall_time_s: float, overrides: dict | None = None) -> dict:
    """Score a run's series (and plot it into ``out`` if given)."""
    analysis = analysis_of(exp)
    metrics = analysis.score(series, exp, seed=seed, duration_s=duration_s,
                             wall_time_s=wall_time_s, overrides=overrides or {})
    if out is not None:
        analysis.plot(series, exp, seed, Path(out), overrides or {}, metrics=metrics)
    return metrics
