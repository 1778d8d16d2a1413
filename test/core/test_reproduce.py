"""``tactile-servo reproduce``: the quick report end to end (every claim a value, a figure and a
verdict; a run made again gives the same numbers; resumed, nothing runs again), the README's
table against the shipped ``docs/claims.json``, the spec file's validation, and the verdicts'
rules on runs made up for them."""
import json
import math
from pathlib import Path

import pytest

from tactile_servo.cli import main as cli_main
from tactile_servo.core.config import ConfigError
from tactile_servo.reproduce.claims import largest_kept_push
from tactile_servo.reproduce.command import reproduce
from tactile_servo.reproduce.documents import (BEGIN, END, claims_markdown, readme_table,
                                               with_readme_table)
from tactile_servo.reproduce.plan import load_spec, tasks_of
from tactile_servo.studies.dispatch import RunTask

ROOT = Path(__file__).resolve().parents[2]
KEYS = {"paper", "id", "claim", "source", "measure", "target", "measured", "measured_text",
        "spread", "runs", "holds", "figures"}
# what the report must answer: paper 000's Figs. 4, 7, 8, 9, the push ladder and the bottle's
# weight; paper 001's every step on both objects, the fixed Jacobian and the time against the
# teach; beyond both
NAMED = {"000": {"fig4_velocity_noisy", "fig7_pid_balances_seeds", "fig7_pid_balances_scenarios",
                 "fig8_less_oscillation", "fig8_gentler_commands", "fig9_no_fall_with_pushes",
                 "fig9_settles_after_pushes", "robust_push_ladder", "weight_not_given",
                 "data_contain_the_system"},
         "001": {"object1_every_step", "object2_every_step", "fixed_jacobian_stays_local",
                 "slower_than_the_teach"},
         "beyond": {"object1_perturbed_starts", "object2_perturbed_starts",
                    "object3_perturbed_starts", "ball_two_dimensions",
                    "one_calibration_for_all"}}


def _without_wall_clock(metrics_file: Path) -> dict:
    m = json.loads(metrics_file.read_text())
    m.pop("realtime_factor")
    for key in ("solve_time_ms", "over_time_budget"):  # the solver's wall clock
        m.get("ddmpc", {}).pop(key, None)
    return m


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return out, reproduce(out, quick=True, progress=False)


def test_the_quick_report_gives_every_named_claim_a_value_a_figure_and_a_verdict(quick):
    out, claims = quick
    assert {p: {c["id"] for c in claims if c["paper"] == p} for p in NAMED} == NAMED
    on_disk = json.loads((out / "claims.json").read_text())
    assert on_disk == claims and all(set(c) == KEYS for c in on_disk)
    for c in claims:
        assert isinstance(c["measured"], float) and math.isfinite(c["measured"]), c["id"]
        assert isinstance(c["holds"], bool) and c["runs"] >= 1, c["id"]
        assert c["figures"], c["id"]
        for name in c["figures"]:
            assert (out / "figures" / name).stat().st_size > 10_000, (c["id"], name)
    html = (out / "report.html").read_text()
    assert all(c["id"] in html for c in claims)
    assert html.count("data:image/png;base64,") == len({f for c in claims for f in c["figures"]})
    assert (out / "claims.md").read_text() == claims_markdown(claims)
    ran = json.loads((out / "run.json").read_text())
    assert ran["failed_runs"] == 0 and len(ran["defaults_sha256"]) == 64
    assert ran["runs_per_group"]["pid_undisturbed"] == len(load_spec("quick").seeds)


def test_resumed_nothing_runs_again_and_a_run_made_again_gives_the_same_numbers(quick):
    out, claims = quick
    results = sorted(out.glob("runs/*/*/result.json")) + sorted(out.glob("map/**/result.json"))
    stamps = {p: p.stat().st_mtime_ns for p in results}
    # one run of each paper made again from nothing: its metrics to the last digit
    again = [out / "runs" / "ddmpc_undisturbed" / "seed-1", out / "runs" / "jacobian_object1" /
             "seed-1"]
    before = {p: _without_wall_clock(p / "metrics.json") for p in again}
    for p in again:
        for f in p.iterdir():
            f.unlink()
    assert reproduce(out, quick=True, progress=False) == claims
    for p in again:
        assert _without_wall_clock(p / "metrics.json") == before[p]
    kept = [p for p in results if p.parent not in again]
    assert all(p.stat().st_mtime_ns == stamps[p] for p in kept)


def test_the_readme_table_is_the_shipped_claims_json():
    shipped = json.loads((ROOT / "docs" / "claims.json").read_text())
    assert readme_table((ROOT / "README.md").read_text()) == claims_markdown(shipped), \
        "README.md's claims table is stale: tactile-servo reproduce --out DIR --readme README.md"


def test_the_readme_table_is_written_between_its_markers():
    claims = [{"paper": "000", "id": "a_b", "source": "Fig. 1", "measured_text": "1 | 2",
               "target": ">= 1", "holds": False, "runs": 3}]
    text = with_readme_table(f"before\n{BEGIN}\nold\n{END}\nafter\n", claims)
    assert text.startswith("before\n") and text.endswith(f"{END}\nafter\n")
    assert readme_table(text) == claims_markdown(claims)
    assert "| 000 | Fig. 1: a b | 1 \\| 2 | >= 1 | **no** | 3 |" in text
    with pytest.raises(ValueError, match="markers"):
        readme_table("no table here")


def test_the_spec_file_is_validated_naming_the_entry(tmp_path):
    (tmp_path / "r.yaml").write_text("full:\n  seeds: [1]\n  ladder_seeds: [1]\n  bogus: 3\n")
    with pytest.raises(ConfigError, match="full.bogus"):
        load_spec("full", tmp_path / "r.yaml")
    (tmp_path / "r.yaml").write_text("full:\n  seeds: [1.5]\n")
    with pytest.raises(ConfigError, match="full.seeds"):
        load_spec("full", tmp_path / "r.yaml")
    (tmp_path / "r.yaml").write_text("full:\n  ladder_n_s: [0.2, 0.1]\n")
    with pytest.raises(ConfigError, match="increasing"):
        load_spec("full", tmp_path / "r.yaml")
    with pytest.raises(ConfigError, match="quick"):
        load_spec("quick", tmp_path / "r.yaml")


def test_every_run_of_the_full_report_is_a_shipped_experiment_and_has_its_own_folder(tmp_path):
    tasks, map_runs = tasks_of(load_spec("full"), tmp_path)
    outs = [t.out for t in tasks + map_runs]
    assert len(set(outs)) == len(outs)
    assert all(Path(t.experiment).is_file() for t in tasks + map_runs)
    assert all(t.driver == "in-process" for t in tasks + map_runs)
    only_000, _ = tasks_of(load_spec("full"), tmp_path, ("000",))
    assert {t.point["group"].split("_")[0] for t in only_000} == {"pid", "ddmpc"}


def _ladder_row(size, seed, fell=False, status="ok"):
    task = RunTask("x", "e.yaml", seed, (), "/tmp/x",
                   point={"label": f"push-{size:g}-seed-{seed}", "group": "g"})
    return {"task": task, "status": status, "metrics": {"bottle_fell": fell}}


def test_the_ladder_ends_at_the_first_size_lost_and_a_failed_run_keeps_nothing():
    sizes = [0.1, 0.2, 0.3]
    rows = [_ladder_row(s, k) for s in sizes for k in range(5)]
    assert largest_kept_push(rows, sizes, 0.8) == 0.3
    rows[5]["metrics"]["bottle_fell"] = True  # 0.2: 4 of 5 kept, still enough
    assert largest_kept_push(rows, sizes, 0.8) == 0.3
    rows[6]["status"] = "error"  # 0.2: 3 of 5
    assert largest_kept_push(rows, sizes, 0.8) == 0.1
    assert largest_kept_push([_ladder_row(0.1, 1, fell=True)], sizes, 0.8) == 0.0


def test_the_command_rejects_a_bad_worker_count_before_anything_runs(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        cli_main(["reproduce", "--workers", "0", "--out", str(tmp_path)])
    assert exc.value.code == 2 and not any(tmp_path.iterdir())
    assert "argument --workers: '0' is not an integer in [1, 64]" in capsys.readouterr().err
