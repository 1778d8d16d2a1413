"""What a sweep writes down (no ROS): ``sweep.json`` (its definition, for resuming) and
``sweep.csv`` (a row per run)."""
from __future__ import annotations

import csv
import json
from pathlib import Path

__all__ = ["write_csv", "check_definition"]

SCALAR = (int, float, bool, str, type(None))


def write_csv(rows: list[dict], path: Path) -> None:
    """``sweep.csv``: a row per run (id, status, error, wall time, the scenario's values, the
    point's parameters, the run's scalar metrics)."""
    scen_cols, point_cols, metric_cols = [], [], []
    for r in rows:
        for k in r["task"].scenario:
            if k not in scen_cols:
                scen_cols.append(k)
        for k in r["task"].point:
            if k not in point_cols:
                point_cols.append(k)
        for k, v in (r.get("metrics") or {}).items():
            if isinstance(v, SCALAR) and k not in metric_cols:
                metric_cols.append(k)
    header = (["run_id", "status", "error", "wall_s"] + [f"scenario.{k}" for k in scen_cols]
              + [f"param.{k}" for k in point_cols] + metric_cols)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            t, m = r["task"], r.get("metrics") or {}
            w.writerow([t.run_id, r["status"], r.get("error", ""), f"{r['wall_s']:.3f}"]
                       + [_cell(t.scenario.get(k)) for k in scen_cols]
                       + [_cell(t.point.get(k)) for k in point_cols]
                       + [_cell(m.get(k)) for k in metric_cols])


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return str(v)


def check_definition(out: Path, definition: dict) -> None:
    """``out/sweep.json`` says what the sweep in ``out`` is: a new sweep writes it, a resumed
    one must be the same (ValueError otherwise)."""
    f = out / "sweep.json"
    if f.is_file():
        old = json.loads(f.read_text())
        if old != definition:
            raise ValueError(f"{out} holds another sweep ({f}): resume needs the same "
                             f"experiment, scenarios, space and driver; choose a new --out")
    out.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps(definition, indent=2))
