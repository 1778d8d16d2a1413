"""A bag that ends early: what it cannot decide is unknown, with the reason; what it decides
stays (tactile_servo.analysis.coverage)."""
from tactile_servo.analysis.coverage import UNKNOWN, mark_unknown


def bottle(fell=False, settling=(1.5, 2.0, None), pushes=(5.0, 10.0, 15.0)):
    return {"bottle_fell": fell, "time_on_skin_s": 12.0, "disturbance_times_s": list(pushes),
            "settling_time_s": list(settling), "overshoot_m": [0.01, 0.02, 0.03]}


def test_no_fall_up_to_the_end_is_unknown_and_so_is_every_push_it_cannot_judge():
    m = mark_unknown(bottle(), end_s=12.0, asked_s=20.0)
    assert m["bottle_fell"] is None and "12.000 s of 20 s" in m[UNKNOWN]["bottle_fell"]
    # the push at 5 s is judged up to 10 s: inside the bag; the one at 10 s up to 15 s: not
    assert m["settling_time_s"] == [1.5, None, None] and m["overshoot_m"] == [0.01, None, None]
    assert set(m[UNKNOWN]) == {"bottle_fell", "settling_time_s[1]", "settling_time_s[2]",
                               "overshoot_m[1]", "overshoot_m[2]"}


def test_a_fall_inside_the_bag_is_decided_and_so_is_what_follows_it():
    m = mark_unknown(bottle(fell=True, settling=(1.5, None, None)), end_s=12.0, asked_s=20.0)
    assert m["bottle_fell"] is True and m["settling_time_s"] == [1.5, None, None]
    assert UNKNOWN not in m


def test_the_ball_and_the_pad_alike():
    ball = mark_unknown({"fell": False, "disturbance_times_s": []}, 3.0, 20.0)
    assert ball["fell"] is None and "fell" in ball[UNKNOWN]
    pad = mark_unknown({"completed": False, "steps_matched": 400, "steps_total": 1570}, 6.0,
                       40.0)
    assert pad["completed"] is None and "400 of 1570" in pad[UNKNOWN]["completed"]
    done = mark_unknown({"completed": True, "steps_matched": 1570, "steps_total": 1570}, 30.0,
                        40.0)
    assert done["completed"] is True and UNKNOWN not in done


def test_stamps_out_of_order_leave_every_push_unknown_but_not_the_fall():
    from tactile_servo.analysis.coverage import mark_timing_unknown

    m = mark_timing_unknown(bottle(fell=False), "stamps out of order on /sim/bottle_state (2)")
    assert m["bottle_fell"] is False and m["settling_time_s"] == [None, None, None]
    assert m[UNKNOWN]["settling_time_s[0]"].startswith("stamps out of order")


def test_the_report_rounds_its_numbers_and_shows_the_run_first():
    from pathlib import Path

    from tactile_servo.analysis.report import _figure_rank, _rows

    rows = dict(_rows({"rms_position_error_m": 0.0037041234, "settling_time_s":
                       [0.7039999999999997, None], "bottle_fell": False,
                       "ddmpc": {"max_slack_ratio": 1.0145688536}}))
    assert rows == {"rms_position_error_m": "0.003704", "settling_time_s": "[0.704, null]",
                    "bottle_fell": "false", "ddmpc.max_slack_ratio": "1.015"}
    pngs = [Path(n) for n in ("ddmpc_status.png", "velocity_noise.png", "run.png")]
    assert [p.name for p in sorted(pngs, key=_figure_rank)] == [
        "run.png", "velocity_noise.png", "ddmpc_status.png"]
