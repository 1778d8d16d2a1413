"""``tactile-servo reproduce [--paper 000|001|all] [--quick] --out DIR``: does the simulation show
what the papers showed? One command runs every claim's runs and writes the answer.

For each claim of each paper (:mod:`tactile_servo.reproduce.claims`) it runs the evaluation seeds
and scenarios with the shipped experiment files (:mod:`tactile_servo.reproduce.plan`,
sizes from ``config/reproduce.yaml``) as one sweep on the existing engine
(:mod:`tactile_servo.studies.dispatch`: each run in its own process, a local Dask cluster bound
to 127.0.0.1; started again on the same ``--out``, finished runs are kept), with the analyses
that are not runs (the FIR noise of Fig. 4, the DDMPC's predictor against the plant, the
calibration map's FIR figures) on the same cluster. Then it scores the claims and writes:

* ``DIR/claims.json``: a list, one object per claim (paper, id, claim, source, measure, target,
  measured, measured_text, spread, runs, holds, figures);
* ``DIR/report.html``: self-contained (the figures inlined), one row per claim and the figures
  in the papers' forms; ``DIR/claims.md``: the README's table;
* ``DIR/run.json``: what ran (commit, the defaults' hash, seeds, machine, wall time);
* ``DIR/figures/``, ``DIR/runs/``, ``DIR/map/``, ``DIR/analyses/``.

``--readme README.md`` writes the table into the README's "Results in brief". Everything but
``run.json``'s wall time is the same on every run of one commit.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import subprocess
import time
from pathlib import Path

from tqdm import tqdm

from tactile_servo.analysis.bottle_plots import plot_velocity_noise
from tactile_servo.analysis.ddmpc_law_plots import plot_law
from tactile_servo.bench.calibration_map import map_result, point_fir_noise
from tactile_servo.bench.skin_noise import configs, rolling_velocity_noise
from tactile_servo.paths import config_dir
from tactile_servo.reproduce.claims import evaluate_claims
from tactile_servo.reproduce.documents import claims_markdown, report_html, with_readme_table
from tactile_servo.reproduce.figures import draw_figures
from tactile_servo.reproduce.plan import (EXPERIMENTS, PAPERS, estimate_s, load_spec, map_spec,
                                          tasks_of)
from tactile_servo.studies.dispatch import cluster_client, dispatch
from tactile_servo.tools.ddmpc_law import law_report
from tactile_servo.spec.arguments import WORKERS

__all__ = ["fir_analysis", "law_analysis", "map_fir_analysis", "reproduce", "defaults_hash",
           "add_arguments", "main"]

ANALYSES = "analyses"


def fir_analysis(out: str) -> dict:
    """Fig. 4: the FIR velocity's noise on the rolling bottle (the shipped skin, seed 1), and
    its plot ``fig4_velocity.png``."""
    vn = rolling_velocity_noise(*configs([]))
    plot_velocity_noise(vn, Path(out) / "fig4_velocity.png")
    return {"fir_ratio": float(vn.fir_ratio), "raw_ratio": float(vn.raw_ratio),
            "true_rms_m_s": float(vn.true_rms_m_s)}


def law_analysis(out: str) -> dict:
    """The DDMPC's predicted position response to a 5 mrad tilt step against the plant's
    (``tactile-servo ddmpc-law``'s predictor, and its figure ``predictor.png``: the law's
    gains beside), and the collector's share of its data."""
    r = law_report(EXPERIMENTS["ddmpc"], modes=False, progress=False)
    plot_law(r.as_dict(), Path(out) / "predictor.png")
    p = r.predictor
    return {"prediction_error": float(p["relative_error_measured"][0]),
            "prediction_error_truth": float(p["relative_error_truth"][0]),
            "collector_share": float(r.dataset["quality"]["collector_share"]),
            "plant_seeds": int(p["plant_seeds"]), "amplitude_rad": float(p["amplitude_rad"])}


def map_fir_analysis(form: str) -> dict:
    """The calibration map's FIR noise figure at each of its points."""
    return point_fir_noise(map_spec(load_spec(form)))


def _analysis(client, name: str, fn, arg, out: Path):
    """A future of ``fn(arg)`` whose result is kept in ``out/analyses/<name>.json`` (None when
    it is there already)."""
    if (out / ANALYSES / f"{name}.json").is_file():
        return None
    return client.submit(fn, arg, key=f"{name}-{time.time_ns()}", pure=False)


def defaults_hash() -> str:
    """SHA-256 over every file of the shipped defaults (config/), by path and content."""
    h = hashlib.sha256()
    root = config_dir()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _commit() -> str:
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"
    return head + (" with uncommitted changes" if dirty else "")


def _by_group(rows: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in rows:
        out.setdefault(r["task"].point["group"], []).append(r)
    return out


def reproduce(out: str | Path, papers: tuple[str, ...] = PAPERS, quick: bool = False,
              workers: int | None = None, progress: bool = True,
              command: str = "tactile-servo reproduce") -> list[dict]:
    """Run what is not on disk yet, score every claim of ``papers``, write the report (module
    docstring); returns the claims."""
    out = Path(out)
    form = "quick" if quick else "full"
    spec = load_spec(form)
    workers = workers or spec.workers
    tasks, map_runs = tasks_of(spec, out, papers)
    names = [n for n, wanted in (("fir", "000"), ("law", "000"), ("map_fir", "beyond"))
             if wanted in papers]
    todo = [t for t in tasks + map_runs if not (Path(t.out) / "result.json").is_file()]
    eta = estimate_s(todo, workers)
    print(f"reproduce ({form}, papers {', '.join(papers)}): {len(tasks) + len(map_runs)} runs "
          f"({len(todo)} to run) and {len(names)} analyses on {workers} workers; about "
          f"{eta / 60:.0f} min", flush=True)
    start = time.monotonic()
    (out / ANALYSES).mkdir(parents=True, exist_ok=True)
    client, cluster = cluster_client(None, workers)
    try:
        fns = {"fir": (fir_analysis, str(out / ANALYSES)),
               "law": (law_analysis, str(out / ANALYSES)), "map_fir": (map_fir_analysis, form)}
        futures = {n: _analysis(client, n, *fns[n], out) for n in names}
        with tqdm(total=len(tasks) + len(map_runs), unit="run", desc="reproduce",
                  disable=not progress) as bar:
            rows = dispatch(client, tasks + map_runs, out, False, bar)
        for name, future in futures.items():
            if future is not None:
                (out / ANALYSES / f"{name}.json").write_text(json.dumps(future.result()))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    analyses = {n: json.loads((out / ANALYSES / f"{n}.json").read_text()) for n in names}
    by_group = _by_group(rows[:len(tasks)])
    if "beyond" in papers:
        mspec = map_spec(spec)
        shipped = {"pid": EXPERIMENTS["pid"], "ddmpc": EXPERIMENTS["ddmpc"]}
        per_point = {pid: shipped for pid in analyses["map_fir"]}
        analyses["map"] = map_result(mspec, per_point, analyses["map_fir"], rows[len(tasks):],
                                     out / "map")
        analyses["map_runs"] = len(map_runs)
    claims = [c.as_dict() for c in evaluate_claims(by_group, analyses, spec.ladder_n_s, papers)]
    draw_figures(out, by_group, analyses, spec.ladder_n_s, papers)
    (out / "claims.json").write_text(json.dumps(claims, indent=2) + "\n")
    (out / "claims.md").write_text(claims_markdown(claims))
    ran = {"command": command, "commit": _commit(), "defaults_sha256": defaults_hash(),
           "form": form, "papers": list(papers),
           "seeds": {"evaluation": spec.seeds, "ladder": spec.ladder_seeds,
                     "mass": spec.mass_seeds, "pad": spec.pad_seeds, "map": spec.map_seeds},
           "runs_per_group": {g: len(rs) for g, rs in by_group.items()},
           "failed_runs": sum(r["status"] != "ok" for r in rows),
           "machine": f"{platform.platform()}, {os.cpu_count()} CPUs, Python "
                      f"{platform.python_version()}",
           "workers": workers, "wall_time_s": round(time.monotonic() - start, 1),
           # a resumed report's wall time is its own; the runs' is theirs, however many calls
           "runs_wall_time_s": round(sum(r.get("wall_s", 0.0) for r in rows), 1)}
    (out / "run.json").write_text(json.dumps(ran, indent=2) + "\n")
    (out / "report.html").write_text(report_html(claims, ran, out / "figures"))
    return claims


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True,
                        help="DIR: report.html, claims.json, claims.md, run.json, figures/ and "
                             "the runs (again on the same DIR: finished runs are kept)")
    parser.add_argument("--paper", choices=("000", "001", "all"), default="all",
                        help="whose claims (all: both papers and the claims beyond them)")
    parser.add_argument("--quick", action="store_true",
                        help="one or two seeds and short runs (config/reproduce.yaml's quick "
                             "form): every claim gets a value and a figure, not a fair verdict")
    parser.add_argument("--workers", type=WORKERS, default=None,
                        help="local Dask workers (default: config/reproduce.yaml's)")
    parser.add_argument("--readme", metavar="README.md", default=None,
                        help="write the claims table into this README's \"Results in brief\"")


def main(args: argparse.Namespace) -> int:
    papers = PAPERS if args.paper == "all" else (args.paper,)
    command = (f"tactile-servo reproduce --paper {args.paper}{' --quick' if args.quick else ''}"
               f" --out {args.out}")
    claims = reproduce(args.out, papers, args.quick, args.workers, command=command)
    print(claims_markdown(claims))
    held = sum(c["holds"] for c in claims)
    print(f"{held} of {len(claims)} claims hold; wrote {args.out}/report.html, claims.json, "
          f"claims.md, run.json")
    if args.readme:
        readme = Path(args.readme)
        readme.write_text(with_readme_table(readme.read_text(), claims))
        print(f"wrote the claims table into {readme}")
    return 0
