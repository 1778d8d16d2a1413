"""The comparison's table: aggregation over seeds and the markdown (no runs)."""
from tactile_servo.compare import _aggregate, _markdown


def run(rms, tv, fell=False, settle=(0.3, None)):
    return {"bottle_fell": fell, "time_on_skin_s": 20.0, "rms_position_error_m": rms,
            "max_abs_position_error_m": 3 * rms, "command_total_variation_rad": tv,
            "realtime_factor": 0.8, "settling_time_s": list(settle)}


def test_aggregate_counts_falls_and_unsettled_pushes():
    s = _aggregate([run(0.002, 2.0), run(0.004, 1.0, fell=True, settle=(0.5, 0.7))])
    assert s["runs"] == 2 and s["falls"] == 1
    assert s["rms_position_error_m"] == {"mean": 0.003, "min": 0.002, "max": 0.004}
    assert s["settling_time_s"]["settled"] == 3 and s["settling_time_s"]["pushes"] == 4
    assert s["settling_time_s"]["max"] == 0.7


def test_markdown_states_ratios_of_the_second_to_the_first():
    summary = {"a": _aggregate([run(0.002, 2.0)]), "b": _aggregate([run(0.003, 0.5)])}
    md = _markdown(["a", "b"], summary, [1], ["b_node.x=1"])
    assert "| falls | 0 / 1 | 0 / 1 |" in md
    assert "| RMS position error [mm] | 2 (2 .. 2) | 3 (3 .. 3) |" in md
    assert "b / a: total variation x0.25, RMS position error x1.50." in md
    assert "Overrides: b_node.x=1." in md


def test_markdown_says_when_no_push_settled():
    summary = {"a": _aggregate([run(0.002, 2.0, settle=(None, None))])}
    assert "| settling after a push | none of 2 settled |" in _markdown(["a"], summary, [1])
