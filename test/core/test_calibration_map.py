"""The calibration map: its summary and claims from runs' metrics, and one small map end to end
(a point, a seed, short runs) on the local cluster."""
import json

import pytest

from tactile_servo.bench.calibration_map import (MapSpec, calibration_map, claims, point_sets,
                                                 point_summary)
from tactile_servo.studies.dispatch import RunTask


def row(case, fell=False, osc=0.002, tv=2.0, settling=(1.0, 2.0, 2.5), status="ok"):
    task = RunTask("x", "e.yaml", 1, (), "/tmp/x", point={"case": case})
    return {"task": task, "status": status,
            "metrics": {"bottle_fell": fell, "rms_position_error_m": osc,
                        "oscillation_rms_m": osc,
                        "command_total_variation_common_rate_rad": tv,
                        "settling_time_s": list(settling)}}


def summary(osc, tv, pushes_fell=False, settling=(1.0, 2.0, 2.5), ladder=(False, False, True)):
    rows = [row("undisturbed", osc=osc, tv=tv) for _ in range(5)]
    rows += [row("pushes", fell=pushes_fell, settling=settling) for _ in range(5)]
    for size, fell in zip((0.02, 0.04, 0.08), ladder):
        rows += [row(f"ladder-{size:g}", fell=fell) for _ in range(5)]
    return point_summary(rows, [1, 2, 3, 4, 5], [0.02, 0.04, 0.08])


def test_the_ladder_is_the_largest_push_up_to_which_every_rung_is_kept():
    s = summary(0.002, 2.0, ladder=(False, True, False))
    assert s["ladder"]["kept_per_size"] == {"0.02": 5, "0.04": 0, "0.08": 5}
    assert s["ladder"]["largest_kept_n_s"] == 0.02  # 0.08 kept, 0.04 not: the ladder ends
    rows = [row("ladder-0.02", fell=k == 0) for k in range(5)]  # 4 of 5 kept: enough
    assert point_summary(rows, [1, 2, 3, 4, 5], [0.02])["ladder"]["largest_kept_n_s"] == 0.02
    rows = [row("ladder-0.02", fell=k < 2) for k in range(5)]  # 3 of 5: not
    assert point_summary(rows, [1, 2, 3, 4, 5], [0.02])["ladder"]["largest_kept_n_s"] == 0.0


def test_each_claim_holds_only_on_its_own_terms():
    pid = summary(0.004, 8.0, pushes_fell=True, ladder=(False, True, True))  # 0.02 N s
    ddmpc = summary(0.002, 2.0, ladder=(False, False, True))  # 0.04 N s: 2x
    assert claims(0.35, pid, ddmpc) == {"1": True, "2": True, "3": True, "4": True}
    assert not claims(0.29, pid, ddmpc)["1"]
    assert not claims(0.35, summary(0.004, 8.0, pushes_fell=True, ladder=(False, True, True))
                      | {"undisturbed": {**pid["undisturbed"], "kept": 4}}, ddmpc)["2"]
    assert not claims(0.35, pid, summary(0.0029, 2.0))["3"]  # oscillation 0.725x
    assert not claims(0.35, pid, summary(0.002, 4.1))["3"]  # total variation 0.51x
    assert not claims(0.35, pid, summary(0.002, 2.0, settling=(1.0, 3.5, None)))["4"]
    assert not claims(0.35, summary(0.004, 8.0, ladder=(False, False, True)), ddmpc)["4"]
    assert not claims(0.35, pid, None)["3"] and not claims(None, pid, ddmpc)["1"]


@pytest.fixture(scope="module")
def small_map(tmp_path_factory):
    """One point, one seed, short runs: bottle_pid and bottle_ddmpc for 2 s, the ladder 3 s."""
    folder = tmp_path_factory.mktemp("exp")

    def write(name, text):
        (folder / name).write_text(text)
        return str(folder / name)

    head = "experiment:\n  ros__parameters:\n"
    pid = write("pid.yaml", head + "    extends: experiments/bottle_pid.yaml\n    name: pid\n"
                                   "    duration_s: 2.0\n")
    ddmpc = write("ddmpc.yaml", head + "    extends: experiments/bottle_ddmpc.yaml\n"
                                       "    name: ddmpc\n    duration_s: 2.0\n")
    spec = MapSpec(scales=[0.5], lags_s=[0.03], seeds=[1], ladder_n_s=[0.02], pid=pid,
                   ddmpc=ddmpc, ladder_push_s=1.0, ladder_run_s=3.0)
    out = tmp_path_factory.mktemp("map")
    return calibration_map(spec, out, workers=2, progress=False), out


def test_a_small_map_runs_every_case_at_its_point_and_writes_its_products(small_map):
    result, out = small_map
    assert (out / "phase.png").stat().st_size > 0
    assert json.loads((out / "map.json").read_text()) == json.loads(json.dumps(result))
    (point,) = result["points"]
    assert point["sets"] == point_sets(0.5, 0.03)
    assert point["fir_noise"] is not None and 0.0 < point["fir_noise"] < 2.0
    for name in ("pid", "ddmpc"):
        c = point["controllers"][name]
        assert c["undisturbed"]["runs"] == c["pushes"]["runs"] == 1
        assert list(c["ladder"]["kept_per_size"]) == ["0.02"]
    # the ladder's run: its one push, its length, no figures
    ran = json.loads(next((out / "points").rglob("undisturbed-seed1/result.json")).read_text())
    assert ran["status"] == "ok"
    ddmpc_task = (out / "points" / "s0.5-tau30ms" / "ddmpc" / "ladder-0.02-seed1")
    assert (ddmpc_task / "metrics.json").is_file() and not (ddmpc_task / "run.png").exists()
    assert not (out / "points" / "s0.5-tau30ms" / "ddmpc-collect").exists()
    metrics = json.loads((ddmpc_task / "metrics.json").read_text())
    assert metrics["disturbance_times_s"] == [1.0] and metrics["duration_s"] == 3.0
    assert "| 0.5 | 30 |" in (out / "map.md").read_text()


def test_a_map_started_again_keeps_its_finished_runs(small_map):
    result, out = small_map
    stamps = {p: p.stat().st_mtime_ns for p in (out / "points").rglob("result.json")}
    spec = MapSpec(**result["spec"])
    again = calibration_map(spec, out, workers=1, progress=False)
    assert {p: p.stat().st_mtime_ns for p in (out / "points").rglob("result.json")} == stamps
    assert again["points"] == result["points"]


def test_a_retuned_map_collects_and_tunes_at_its_point_and_runs_the_tuned_files(tmp_path):
    """With a retune budget the point gets its own DDMPC data (collected at the point's skin)
    and both controllers tuned there the same way; the map's runs are the tuned files'."""
    import yaml

    head = "experiment:\n  ros__parameters:\n"
    pid, ddmpc = tmp_path / "pid.yaml", tmp_path / "ddmpc.yaml"
    pid.write_text(head + "    extends: experiments/bottle_pid.yaml\n    name: pid\n"
                          "    duration_s: 2.0\n")
    ddmpc.write_text(head + "    extends: experiments/bottle_ddmpc.yaml\n    name: ddmpc\n"
                            "    duration_s: 2.0\n")
    spec = MapSpec(scales=[1.0], lags_s=[0.03], seeds=[1], ladder_n_s=[0.02], pid=str(pid),
                   ddmpc=str(ddmpc), ladder_push_s=1.0, ladder_run_s=3.0, retune_budget=2,
                   retune_count=1, effort_weight=1.0)
    result = calibration_map(spec, tmp_path / "map", workers=2, progress=False)
    folder = tmp_path / "map" / "points" / "s1-tau30ms"
    (point,) = result["points"]
    assert point["experiments"] == {"pid": str(folder / "pid_tuned.yaml"),
                                    "ddmpc": str(folder / "ddmpc_tuned.yaml")}
    for key in ("pid", "ddmpc"):
        record = json.loads((folder / f"{key}_tuned.json").read_text())
        assert record["budget_runs"] == 2 and record["effort_weight"] == 1.0
        assert set(point_sets(1.0, 0.03)) <= set(record["sets"])
        assert point["controllers"][key]["undisturbed"]["runs"] == 1
    tuned = yaml.safe_load((folder / "ddmpc_tuned.yaml").read_text())
    assert tuned["ddmpc_controller"]["ros__parameters"]["dataset_file"] == \
        str(folder / "collect" / "dataset.npz")
    # the collection's quality is recorded: closed-loop data, mostly the collector's law
    quality = json.loads((folder / "collect" / "metrics.json").read_text())["dataset"]["quality"]
    assert 0.5 < quality["collector_share"] <= 1.0
    assert quality["input_hankel_rank"] == quality["input_hankel_rank_needed"]
