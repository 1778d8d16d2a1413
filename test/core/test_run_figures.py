"""The ball's and the pad's run.png show the outcome: the run's own span, only the pushes that
acted (with their size and direction), the set points or the step threshold, and a marker where
the ball fell or the servo stopped the pad; checked from what each figure drew (the bottle's:
test_bottle_analysis.py; the comparisons': test_compare.py)."""
import numpy as np

from tactile_servo.analysis.bottle import BottleSeries
from tactile_servo.analysis.pad import PadSeries
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.experiment import load_experiment


def _verticals(ax, color):
    return sorted(float(ln.get_xdata()[0]) for ln in ax.get_lines()
                  if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]
                  and ln.get_color() == color)


def test_the_ball_figure_spans_the_run_shows_the_pushes_that_acted_and_marks_the_fall(
        tmp_path, saved_figures):
    from tactile_servo.analysis.ball_plots import plot

    exp = load_experiment(resolve_config_path("experiments/ball_pid.yaml"))
    t = np.arange(0.5, 6.0, 0.004)
    c = np.full_like(t, 0.13)
    lateral = np.where(t >= 4.0, 0.06, 0.0)  # off the skin's edge (40 mm) from 4 s
    zeros = np.zeros_like(t)
    series = BottleSeries(t, c, zeros, zeros, t, c, zeros, np.ones_like(t, dtype=bool), t, zeros,
                          t, np.zeros((len(t), 7)), l_true=lateral, l_meas=lateral, roll=zeros)
    overrides = {"ball_sim": {"sim.world.disturbance.times_s": [0.2, 1.0, 5.0],
                              "sim.world.disturbance.impulses_x_n_s": [0.01, -0.02, 0.03],
                              "sim.world.disturbance.impulses_y_n_s": [0.0, 0.005, 0.0]}}
    f = plot(series, exp, 1, tmp_path, overrides)
    assert f.span_s == (0.5, t[-1])
    assert f.pushes == [(1.0, -0.02, 0.005)]  # 0.2 s: before the run; 5 s: after the fall
    assert f.fell_at_s == t[np.argmax(t >= 4.0)]
    axes = saved_figures["run.png"].axes
    for ax in axes:
        assert ax.get_xlim() == f.span_s
        assert _verticals(ax, "0.6") == [1.0]  # the push
        assert _verticals(ax, "C3") == [f.fell_at_s]  # the fall
    assert axes[0].get_title().startswith("ball_pid, seed 1: fell at 4.00 s")
    assert "push -0.02, +0.005 N s" in [a.get_text() for a in axes[0].texts]
    assert [ax.get_ylabel().split(" [")[-1].split("]")[0] for ax in axes] == \
        ["mm", "mm", "mrad"]  # errors in mm, both commands in mrad


def _pad_series(t, steps, statuses):
    k = len(t)
    return PadSeries(t, np.ones((k, 5, 8)), t, np.zeros((k, 3)), t, np.full(k, 5.0), t,
                     np.zeros((k, 3)),
                     [{"t": float(a), "step": int(b), "ncc": 0.95, "status": c}
                      for a, b, c in zip(t, steps, statuses)])


def test_the_pad_figure_spans_the_run_and_marks_where_the_servo_stopped_the_pad(tmp_path, saved_figures):
    from tactile_servo.analysis.pad_plots import plot

    exp = load_experiment(resolve_config_path("experiments/jacobian_object1.yaml"))
    t = np.arange(0.2, 4.0, 0.02)
    steps = np.minimum(np.arange(len(t)), 120)
    statuses = ["FOLLOWING"] * len(t)
    stop = int(np.argmax(t >= 3.0))
    statuses[stop:] = ["FAILED"] * (len(t) - stop)
    threshold = {"jacobian_servo": {"servo.sequencer.ncc_threshold": 0.85}}  # not the default
    f = plot(_pad_series(t, steps, statuses), exp, 2, tmp_path, threshold)
    assert f.span_s == (0.2, t[-1])
    assert f.halted == (t[stop], "FAILED")
    assert (f.steps_matched, f.steps_total) == (120, 1570)
    assert f.ncc_threshold == 0.85
    axes = saved_figures["run.png"].axes
    for ax in axes:
        assert ax.get_xlim() == f.span_s
        assert _verticals(ax, "C3") == [t[stop]]
    assert axes[0].get_title() == \
        f"jacobian_object1, seed 2: 120 of 1570 steps matched, FAILED at {t[stop]:.2f} s"
    following = plot(_pad_series(t, steps, ["FOLLOWING"] * len(t)), exp, 2, tmp_path)
    assert following.halted is None
    assert saved_figures["run.png"].axes[0].get_title().endswith("still following")
