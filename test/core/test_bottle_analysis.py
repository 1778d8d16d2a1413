"""The bottle analysis scores what ran: the run's own push schedule, and an in-process run's
series kept for the figures drawn later (a comparison's)."""
import json

import numpy as np

from tactile_servo.analysis.bottle import SERIES_NAME, BottleSeries, run_series, score
from tactile_servo.paths import resolve_config_path
from tactile_servo.run import run
from tactile_servo.spec.experiment import load_experiment
from tactile_servo.studies.compare import compare

PID = "experiments/bottle_pid.yaml"
ONE_PUSH = ["bottle_sim.sim.world.disturbance.times_s=[1.0]",
            "bottle_sim.sim.world.disturbance.impulses_n_s=[0.01]"]
WALL_CLOCK = {"realtime_factor", "wall_time_s", "layout"}


def test_the_metrics_score_the_push_schedule_the_run_had_not_the_files():
    m = run(PID, None, driver="in-process", seed=1, duration_s=2.0, sets=ONE_PUSH)
    assert m["disturbance_times_s"] == [1.0]  # the file has 5, 10 and 15 s
    assert len(m["settling_time_s"]) == 1 and len(m["overshoot_m"]) == 1
    none = run(PID, None, driver="in-process", seed=1, duration_s=2.0,
               sets=["bottle_sim.sim.world.disturbance.times_s=[]",
                     "bottle_sim.sim.world.disturbance.impulses_n_s=[]"])
    assert none["disturbance_times_s"] == [] and none["settling_time_s"] == []


def test_an_in_process_run_leaves_its_series_which_scores_as_the_run_did(tmp_path):
    m = run(PID, tmp_path, driver="in-process", seed=2, duration_s=1.5, sets=ONE_PUSH)
    assert (tmp_path / SERIES_NAME).is_file() and not (tmp_path / "bag").exists()
    s = run_series(tmp_path)
    assert isinstance(s, BottleSeries) and len(s.t_truth) == 375  # a sample per 250 Hz frame
    assert s.q_command.ndim == 2 and s.q_command.shape[1] == 7
    exp = load_experiment(resolve_config_path(PID))
    again = score(s, exp, seed=2, duration_s=1.5, wall_time_s=1.0,
                  overrides={"bottle_sim": {"sim.world.disturbance.times_s": [1.0]}})
    def text(metrics):  # NaN (no quiet window in 1.5 s) compares equal as text
        return json.dumps({k: v for k, v in metrics.items() if k not in WALL_CLOCK},
                          sort_keys=True)

    assert text(again) == text(m)


def test_a_series_file_round_trips_every_field(tmp_path):
    s = BottleSeries(*(np.arange(3.0) + k for k in range(4)), np.arange(2.0), np.ones(2),
                     np.zeros(2), np.array([True, False]), np.arange(2.0), np.ones(2),
                     np.arange(2.0), np.ones((2, 7)),
                     [{"t": 0.5, "ok": "true", "solve_time_ms": "1.2"}], {"/a": 3},
                     [(0.25, "lift", "start")])
    s.save(tmp_path / "s.npz")
    back = BottleSeries.load(tmp_path / "s.npz")
    for name in ("t_truth", "c_true", "v_true", "gap", "t_features", "c_meas", "v_meas",
                 "in_contact", "t_tilt", "alpha", "t_command", "q_command"):
        np.testing.assert_array_equal(getattr(back, name), getattr(s, name))
    assert back.in_contact.dtype == bool
    assert (back.ddmpc_status, back.message_counts, back.fault_events) == \
        (s.ddmpc_status, s.message_counts, s.fault_events)


def test_an_in_process_comparison_draws_its_figures_from_the_runs_series(tmp_path):
    result = compare([PID, "experiments/bottle_ddmpc.yaml"], [1], tmp_path, driver="in-process",
                     duration_s=1.0, sets=ONE_PUSH)
    for name in ("comparison.md", "fig7_position_error.png", "fig8_commands.png",
                 "metrics.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert result["runs"]["bottle_pid"][0]["disturbance_times_s"] == [1.0]


def test_the_run_figure_spans_the_run_shows_the_pushes_that_acted_and_marks_the_fall(tmp_path):
    """run.png's content, from what it drew: the series' own span (not the file's 20 s), only
    the pushes inside it and before the fall (with their impulses, signed), the set point, and
    the fall where the truth left the skin."""
    from tactile_servo.analysis.bottle_plots import plot

    t = np.arange(0.5, 6.0, 0.004)
    c = np.full_like(t, 0.13)
    c[t >= 1.0] = 0.14
    gap = np.where(t >= 4.0, 0.05, 0.0)  # off the skin from 4 s
    none = np.zeros(0)
    series = BottleSeries(t, c, np.zeros_like(t), gap, t, c, np.zeros_like(t),
                          np.ones_like(t, dtype=bool), t, np.zeros_like(t), t,
                          np.zeros((len(t), 7)), l_true=none)
    exp = load_experiment(resolve_config_path(PID))
    overrides = {"bottle_sim": {"sim.world.disturbance.times_s": [0.2, 1.0, 5.0, 12.0],
                                "sim.world.disturbance.impulses_n_s": [0.01, -0.02, 0.03,
                                                                       0.04]}}
    drawn = plot(series, exp, 1, tmp_path, overrides)
    assert drawn.span_s == (0.5, t[-1])
    assert drawn.pushes == [(1.0, -0.02)]  # 0.2 s: before the bag; 5 s: after the fall
    assert drawn.fell_at_s == t[np.argmax(t >= 4.0)]
    assert drawn.reference_m == 0.13
    assert (tmp_path / "run.png").stat().st_size > 0
    kept = plot(BottleSeries(t, c, np.zeros_like(t), np.zeros_like(t), t, c, np.zeros_like(t),
                             np.ones_like(t, dtype=bool), t, np.zeros_like(t), t,
                             np.zeros((len(t), 7))), exp, 1, tmp_path, overrides)
    assert kept.fell_at_s is None and kept.pushes == [(1.0, -0.02), (5.0, 0.03)]
