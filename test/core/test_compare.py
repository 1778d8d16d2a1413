"""The comparison's table and figures: aggregation over seeds, the markdown and the plots
(no runs)."""
import numpy as np
import pytest

from tactile_servo.studies.comparison import aggregate, bottle_markdown


def run(rms, tv, fell=False, settle=(0.3, None)):
    return {"bottle_fell": fell, "time_on_skin_s": 20.0, "rms_position_error_m": rms,
            "max_abs_position_error_m": 3 * rms, "command_total_variation_rad": tv,
            "realtime_factor": 0.8, "settling_time_s": list(settle)}


def test_aggregate_counts_falls_and_unsettled_pushes():
    s = aggregate([run(0.002, 2.0), run(0.004, 1.0, fell=True, settle=(0.5, 0.7))])
    assert s["runs"] == 2 and s["falls"] == 1
    assert s["rms_position_error_m"] == {"mean": 0.003, "min": 0.002, "max": 0.004}
    assert s["settling_time_s"]["settled"] == 3 and s["settling_time_s"]["pushes"] == 4
    assert s["settling_time_s"]["max"] == 0.7


def test_markdown_states_ratios_of_the_second_to_the_first():
    summary = {"a": aggregate([run(0.002, 2.0)]), "b": aggregate([run(0.003, 0.5)])}
    md = bottle_markdown(["a", "b"], summary, [1], ["b_node.x=1"])
    assert "| falls | 0 / 1 | 0 / 1 |" in md
    assert "| RMS position error [mm] | 2 (2 .. 2) | 3 (3 .. 3) |" in md
    assert "b / a: total variation x0.25, RMS position error x1.50." in md
    assert "Overrides: b_node.x=1." in md


def test_markdown_says_when_no_push_settled():
    summary = {"a": aggregate([run(0.002, 2.0, settle=(None, None))])}
    assert "| settling after a push | none of 2 settled |" in bottle_markdown(["a"], summary, [1])


def pad_run(matched, total=1570, t=None, failed=None):
    return {"steps_matched": matched, "steps_total": total, "completed": matched == total,
            "failed_step": failed, "time_to_complete_s": t, "teach_duration_s": 15.7,
            "ncc_at_switch": {"min": 0.9, "median": 0.97},
            "path_error_m": {"max": 0.002, "rms": 0.0005}, "max_contact_force_n": 9.5,
            "tracked_y_m": matched * 1e-4}


def test_the_pad_comparison_has_a_row_per_run_and_counts_completions():
    from tactile_servo.studies.comparison import pad_markdown

    runs = {"updated": [pad_run(1570, t=16.0), pad_run(1570, t=17.27)],
            "fixed": [pad_run(52, failed=52), pad_run(51, failed=51)]}
    md = pad_markdown(["updated", "fixed"], runs, [1, 2])
    assert "| updated | 1 | 1570 / 1570 | 157.0 | - | 16 | 15.7 | 0.900 / 0.970 | 2.00 / 0.50 " \
           "| 9.5 |" in md
    assert "| fixed | 2 | 51 / 1570 | 5.1 | 51 | - |" in md
    assert "- updated: 2 of 2 runs matched every step; time to complete / teach duration " \
           "1.02 .. 1.10; path error at a match at most 2.00 mm" in md
    assert "- fixed: 0 of 2 runs matched every step; path error at a match at most 2.00 mm\n" in md
    scenarios = pad_markdown(["fixed"], runs, ["pad_eval-00000", "pad_eval-00001"],
                             label_name="scenario")
    assert scenarios.startswith("2 scenarios: pad_eval-00000 .. pad_eval-00001.")
    assert "| fixed | pad_eval-00001 | 51 / 1570 |" in scenarios


def bottle_series(t, c, alpha):
    from tactile_servo.analysis.bottle import BottleSeries

    n, zeros = len(t), np.zeros(len(t))
    return BottleSeries(t, c, zeros, zeros, t, c, zeros, np.ones(n, dtype=bool), t, alpha, t,
                        np.zeros((n, 7)))


def test_the_comparison_figures_draw_every_run_of_every_experiment(tmp_path, saved_figures):
    """Figs. 7 and 8 have a panel per experiment with a line per seed, its position error (mm,
    about that experiment's reference) and its tilt command (mrad, as in run.png), over the
    runs' span, with the pushes that acted, the set point and a cross where a run fell;
    ``metrics.png`` a bar per experiment and seed; from series written here, so the expected
    curves are known."""
    from PIL import Image

    from tactile_servo.studies.comparison import bottle_figures, metrics_figure

    names, seeds = ["pid", "ddmpc"], [1, 2]
    reference = {"pid": 0.13, "ddmpc": 0.12}
    t = np.arange(0.5, 2.5, 0.004)
    data = {}
    for i, n in enumerate(names):
        for s in seeds:  # a curve of its own for every run
            c = 0.13 + 0.001 * (i + 1) * s * np.sin(2 * np.pi * t / (1 + i + s))
            alpha = 0.01 * (2 * i + s) * np.cos(2 * np.pi * t)
            data[(n, s)] = (c, alpha)
            folder = tmp_path / n / f"seed-{s}"
            folder.mkdir(parents=True)
            bottle_series(t, c, alpha).save(folder / "series.npz")
    saved = saved_figures
    runs = {n: [run(0.001 * (i + 1) * s, 0.5 * (i + s)) for s in seeds]
            for i, n in enumerate(names)}
    # ddmpc's seed 2 lost the bottle 1 s into its run (at 1.5 s)
    runs["ddmpc"][1] = {**runs["ddmpc"][1], "bottle_fell": True, "time_on_skin_s": 1.0}
    pushes = {"pid": [(0.2, 0.1), (1.0, -0.05), (2.0, 0.07), (9.0, 0.1)],
              "ddmpc": [(1.0, -0.05), (2.0, 0.07)]}
    panels = bottle_figures(tmp_path, names, seeds, reference, pushes, runs)
    metrics_figure(tmp_path, names, seeds, runs)

    pid, ddmpc = panels
    assert pid.span_s == ddmpc.span_s == (0.5, t[-1])  # the runs' own span
    assert pid.pushes == [(1.0, -0.05), (2.0, 0.07)]  # 0.2 s: before the runs; 9 s: after them
    assert ddmpc.pushes == [(1.0, -0.05), (2.0, 0.07)]  # 2 s acted in seed 1's run
    assert (pid.falls, pid.kept) == ([], 2) and (ddmpc.falls, ddmpc.kept) == ([("seed 2", 1.5)], 1)
    assert pid.reference_m == 0.13 and ddmpc.reference_m == 0.12
    for fname, expected in (("fig7_position_error.png",
                             lambda n, s: 1e3 * (data[(n, s)][0] - reference[n])),
                            ("fig8_commands.png", lambda n, s: 1e3 * data[(n, s)][1])):
        # 11 in wide, 3.2 in per experiment, at 100 dpi
        assert Image.open(tmp_path / fname).size == (1100, 640), fname
        axes = saved[fname].axes
        assert [ax.get_title().split(":")[0] for ax in axes] == names, fname
        assert axes[1].get_title().startswith("ddmpc: kept 1 / 2"), fname
        for ax, n, panel in zip(axes, names, panels):
            assert ax.get_xlim() == panel.span_s
            lines = [ln for ln in ax.get_lines() if ln.get_label().startswith("seed")]
            assert [ln.get_label() for ln in lines] == [f"seed {s}" for s in seeds]
            for ln, s in zip(lines, seeds):
                np.testing.assert_array_equal(ln.get_xdata(), t)
                np.testing.assert_allclose(ln.get_ydata(), expected(n, s), rtol=1e-12)
            verticals = sorted(ln.get_xdata()[0] for ln in ax.get_lines()
                               if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] ==
                               ln.get_xdata()[1] and ln.get_linestyle() == "--")
            assert verticals == [p for p, _ in panel.pushes]
            crosses = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
            assert [float(ln.get_xdata()[0]) for ln in crosses] == \
                pytest.approx([fall for _, fall in panel.falls], abs=0.004)
    assert Image.open(tmp_path / "metrics.png").size == (1300, 380)
    axes = saved["metrics.png"].axes
    assert len(axes) == 3
    for ax, (key, k) in zip(axes, (("rms_position_error_m", 1e3),
                                   ("max_abs_position_error_m", 1e3),
                                   ("command_total_variation_rad", 1.0))):
        heights = [p.get_height() for p in ax.patches]
        assert heights == pytest.approx([k * r[key] for n in names for r in runs[n]])
    # what is drawn reaches the file: another reference moves the error curves' pixels
    before = np.asarray(Image.open(tmp_path / "fig7_position_error.png"))
    bottle_figures(tmp_path, names, seeds, {"pid": 0.125, "ddmpc": 0.12}, pushes, runs)
    assert not np.array_equal(before, np.asarray(Image.open(tmp_path / "fig7_position_error.png")))


def test_the_pad_comparison_marks_where_each_servo_stopped_the_pad(tmp_path, saved_figures):
    from tactile_servo.studies.comparison import pad_figures

    saved = saved_figures
    for seed, (stop, status) in ((1, (40, "COMPLETE")), (2, (25, "FAILED"))):
        folder = tmp_path / "updated" / f"seed-{seed}"
        folder.mkdir(parents=True)
        rows = [f"{0.5 + 0.1 * i:.9f},{min(i, stop)},0.95,"
                f"{status if i >= stop else 'FOLLOWING'}" for i in range(50)]
        (folder / "steps.csv").write_text("t_s,step,ncc,status\n" + "\n".join(rows) + "\n")
    runs = {"updated": [{**pad_run(40, total=40), "completed": True},
                        {**pad_run(25, total=40), "completed": False}]}
    assert pad_figures(tmp_path, ["updated"], [1, 2], runs) == ["steps.png"]
    ax = saved["steps.png"].axes[0]
    crosses = [(float(ln.get_xdata()[0]), float(ln.get_ydata()[0])) for ln in ax.get_lines()
               if ln.get_marker() == "x"]
    np.testing.assert_allclose(crosses, [(0.5 + 0.1 * 40, 40), (0.5 + 0.1 * 25, 25)])
    assert ax.get_xlim() == pytest.approx((0.5, 0.5 + 0.1 * 49))
    assert ax.get_title().startswith("updated: 1 / 2 completed")
