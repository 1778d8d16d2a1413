"""The comparison's table: aggregation over seeds and the markdown (no runs)."""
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
