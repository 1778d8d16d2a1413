"""``tactile-servo analyze BAG --out DIR``: a run's metrics, figures and HTML report from its bag.

The bag alone is enough: the runner records the run's description
(:mod:`tactile_servo.spec.run_description`) with it, and the simulator's loop status (on
/diagnostics) gives the wall time the run took. The graph runner scores its own runs with
:func:`analyze_bag` too, so a report made later from a copied bag equals the live one. A bag
cut short (a crash: its samples end before the run's duration) is analysed as far as it goes:
``bag_ends_s`` in the metrics, and the report says so.
"""
from __future__ import annotations

import argparse
import base64
import html
import json
import sys
import time
from pathlib import Path

from tactile_servo.analysis.coverage import UNKNOWN, mark_timing_unknown, mark_unknown
from tactile_servo.analysis.products import finish_run
from tactile_servo.analysis.provenance import run_source
from tactile_servo.analysis.recording import BagInfo, read_description
from tactile_servo.analysis.scoring import analyse_series, analysis_of
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.bag import BagError, metadata_counts
from tactile_servo.spec.experiment import load_experiment
from tactile_servo.spec.run_description import RunDescription
from tactile_servo.spec.arguments import SEED

__all__ = ["analyze_bag", "write_report", "REPORT_NAME", "add_arguments", "main"]

REPORT_NAME = "report.html"
# a bag whose first sample is later than this after 0, or whose last is earlier than this
# before the run's duration, missed the run's start or end (frames are 3-10 ms apart)
EDGE_TOLERANCE_S = 0.05


def analyze_bag(bag: str | Path, out: str | Path | None,
                description: RunDescription | None = None) -> dict:
    """Metrics (and, with ``out``, ``metrics.json``, the scenario's figures and
    ``report.html``) of the run recorded in ``bag``. ``description`` replaces the bag's own
    (for a bag recorded without one)."""
    bag = Path(bag)
    desc = description or read_description(bag)
    exp = desc.experiment()
    info = BagInfo()
    analysis = analysis_of(exp)
    series = analysis.series_from_bag(bag, info)
    if not info.counts:
        raise BagError(bag, "no message could be read" + (
            f": {info.damage[0].text()}" if info.damage else ""))
    # the simulator's loop wall time (cumulative in every loop status: the last one recorded)
    wall = float(info.loop.get("loop_wall_s", 0.0))
    out = Path(out) if out is not None else None
    started = time.time()  # the report shows the figures made from here on
    # cut short: the samples end before the sim time the run was asked for (a recorder that
    # died, a damaged file); the simulator's final loop status is no test, a recorder may miss
    # it at the end. Scored over what the bag covers; what it cannot decide is unknown.
    cut_short = series.end_s < desc.duration_s - EDGE_TOLERANCE_S
    covered = max(series.end_s, 0.0) if cut_short else desc.duration_s
    metrics = analyse_series(series, exp, out, seed=desc.seed, duration_s=covered,
                             wall_time_s=wall, overrides=desc.overrides)
    metrics["duration_s"] = desc.duration_s
    metrics["layout"] = desc.layout
    if cut_short:
        metrics["bag_ends_s"] = series.end_s
        mark_unknown(metrics, series.end_s, desc.duration_s)
    if info.stamps_out_of_order:
        metrics["stamps_out_of_order"] = dict(info.stamps_out_of_order)
        mark_timing_unknown(metrics, "header stamps out of order or duplicated on " + ", ".join(
            f"{t} ({n})" for t, n in sorted(info.stamps_out_of_order.items())))
    damaged = _damage(bag, info)
    if damaged:
        metrics["bag_damaged"] = damaged
    if series.start_s > EDGE_TOLERANCE_S:  # the recorder missed the run's beginning
        metrics["bag_starts_s"] = series.start_s
    if info.process_faults:
        metrics["process_faults"] = info.process_faults
    if out is not None:
        if analysis.report_figures is not None:
            analysis.report_figures(series, exp, desc.seed, out, desc.overrides)
        finish_run(exp, metrics, series, run_source(f"graph ({desc.layout})", exp.name, desc.seed),
                   out, desc.overrides)
        figures = [p for p in sorted(out.glob("*.png")) if p.stat().st_mtime >= started - 1.0]
        write_report(out, metrics, desc, bag, figures)
    return metrics


def _damage(bag: Path, info: BagInfo) -> dict | None:
    """Where the bag stops being sound, and the messages its metadata counts that were not
    read (None: sound and complete)."""
    expected = metadata_counts(bag) if bag.is_dir() else None
    missing = {topic: n - info.counts.get(topic, 0) for topic, n in (expected or {}).items()
               if info.counts.get(topic, 0) < n}
    if not info.damage and not missing:
        return None
    out: dict = {"where": [d.text() for d in info.damage]}
    if missing:
        out["messages_not_read"] = missing
    return out


def _rows(metrics: dict, prefix: str = "", unknown: dict | None = None
          ) -> list[tuple[str, str]]:
    """The metrics as (dotted name, value) rows; message counts stay one row each; an outcome
    the bag cannot decide reads "unknown"."""
    unknown = metrics.get(UNKNOWN, {}) if unknown is None else unknown
    rows = []
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            rows += _rows(value, name + ".", unknown)
        elif isinstance(value, float):
            rows.append((name, _number(value)))
        elif value is None and name in unknown:
            rows.append((name, "unknown"))
        elif isinstance(value, list) and any(isinstance(v, float) for v in value):
            rows.append((name, "[" + ", ".join(_number(v) if isinstance(v, float) else
                                               json.dumps(v) for v in value) + "]"))
        else:
            rows.append((name, json.dumps(value)))
    return rows


def _number(value: float) -> str:
    """Four significant digits: what a reader compares (metrics.json keeps every digit)."""
    return f"{value:.4g}"


# the outcome first: the run itself, then how the velocity was measured, then the solver
FIGURE_ORDER = ("run", "steps", "velocity_noise")


def _figure_rank(png: Path) -> tuple[int, str]:
    stem = png.stem
    return (FIGURE_ORDER.index(stem) if stem in FIGURE_ORDER else len(FIGURE_ORDER), stem)


def write_report(out: Path, metrics: dict, desc: RunDescription, bag: Path,
                 figures: list[Path]) -> Path:
    """One self-contained HTML page: the run, the ``figures`` (embedded), the metrics."""
    esc = html.escape
    name = esc(str(metrics.get("experiment", "")))
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{name} seed {desc.seed}"
             f"</title><style>body{{font-family:sans-serif;max-width:1150px;"
             "margin:1em auto}table{border-collapse:collapse}td{border-bottom:1px solid #ddd;"
             "padding:2px 8px;font-family:monospace;font-size:90%}.warn{background:#fee;"
             "padding:.5em;border:1px solid #c33}img{max-width:100%}</style></head><body>",
             f"<h1>{name}, seed {desc.seed}</h1>",
             f"<p>Experiment <code>{esc(desc.experiment_path)}</code>, "
             f"{'real time' if desc.realtime else 'lockstep'}, layout {esc(desc.layout)}, "
             f"{desc.duration_s:g} s of sim time asked for; bag <code>{esc(str(bag))}</code>.</p>"]
    if "bag_ends_s" in metrics:
        parts.append(f"<p class='warn'>The bag was cut short: it ends at sim time "
                     f"{metrics['bag_ends_s']:.3f} s of {desc.duration_s:g} s. Everything below "
                     f"covers the run up to there.</p>")
    if metrics.get("bag_damaged"):
        damaged = metrics["bag_damaged"]
        missing = damaged.get("messages_not_read", {})
        parts.append("<p class='warn'>The bag is damaged: " + esc("; ".join(damaged["where"]))
                     + (f". Its metadata counts {sum(missing.values())} messages more than "
                        f"could be read." if missing else "") + "</p>")
    unknown = metrics.get(UNKNOWN) or {}
    if unknown:
        parts.append("<p class='warn'>Unknown, because the bag does not cover it:</p><ul>"
                     + "".join(f"<li><code>{esc(k)}</code>: unknown ({esc(v)})</li>"
                               for k, v in unknown.items()) + "</ul>")
    if "bag_starts_s" in metrics:
        parts.append(f"<p class='warn'>The bag starts late: its first sample is at sim time "
                     f"{metrics['bag_starts_s']:.3f} s (the recorder subscribed after the "
                     f"simulator started; see experiment.start_when_subscribed).</p>")
    sets = {n: v for n, v in desc.overrides.items() if v}
    if sets:
        parts.append("<h2>Overrides</h2><pre>" + esc(json.dumps(sets, indent=1)) + "</pre>")
    for png in sorted(figures, key=_figure_rank):
        data = base64.b64encode(png.read_bytes()).decode()
        parts.append(f"<h2>{esc(png.stem)}</h2><img alt='{esc(png.name)}' "
                     f"src='data:image/png;base64,{data}'>")
    parts.append("<h2>Metrics</h2><table>" + "".join(
        f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>" for k, v in _rows(metrics)) + "</table>")
    parts.append("</body></html>\n")
    path = out / REPORT_NAME
    path.write_text("\n".join(parts))
    return path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="a rosbag2 MCAP folder (or its .mcap file) the runner wrote")
    parser.add_argument("--out", required=True,
                        help="folder for metrics.json, PNGs, report.html")
    parser.add_argument("--experiment", help="for a bag without a run description: the "
                        "experiment file it was recorded with")
    parser.add_argument("--seed", type=SEED, help="with --experiment: the run's seed")


def main(args: argparse.Namespace) -> int:
    description = None
    if args.experiment:
        exp = load_experiment(resolve_config_path(args.experiment))
        description = RunDescription.of(exp, seed=exp.run.seed if args.seed is None else
                                        args.seed, duration_s=exp.run.duration_s,
                                        realtime=False, layout="unknown", overrides={})
    out = Path(args.out)
    metrics = analyze_bag(args.bag, out, description)
    if "bag_ends_s" in metrics:
        print(f"the bag was cut short: it ends at sim time {metrics['bag_ends_s']:.3f} s; "
              f"unknown: {', '.join(metrics.get(UNKNOWN) or {}) or 'nothing'}", file=sys.stderr)
    for where in (metrics.get("bag_damaged") or {}).get("where", []):
        print(f"the bag is damaged: {where}", file=sys.stderr)
    # what metrics.json holds, but the per-topic message counts (long, and in that file)
    print(json.dumps({k: v for k, v in metrics.items() if k != "message_counts"}, indent=2))
    print(f"wrote {out / 'metrics.json'} (also the message counts), {out / REPORT_NAME} and "
          f"plots in {out}")
    return 0
