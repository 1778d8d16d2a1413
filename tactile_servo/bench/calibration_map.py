"""``tactile-servo bench calibration-map``: where each controller of paper 000 keeps the bottle,
over the skin's read-out and the arm's lag, and where the paper's four claims hold at once.

The two axes:

* the read-out scale ``s``: the read-out effects whose error passes the features' FIR (creep and
  hysteresis, and the rows' common-mode gain; docs/skin_noise.md) at ``s`` times
  :data:`SCALE_ONE`, the shipped defaults (``sim_bridge.bottle.skin.ReadoutConfig``): ``s = 0``
  is the skin without them, ``s = 1`` the shipped skin;
* the arm drives' tracking time constant (``bottle_sim.sim.world.arm.tracking_time_constant_s``).

At each point:

* the FIR noise figure of ``tactile-servo bench skin-noise`` (its rolling motion, seed 1);
* the controllers: by default the experiments' own (tuned at the shipped point), the DDMPC
  with its shipped data: the map shows how far one calibration carries. With
  ``MapSpec.retune_budget`` > 0 (``--retune BUDGET``) each point gets its own: the DDMPC's data
  collected there (``MapSpec.collect``, its own collecting PID: the DDMPC learns its collector's
  law, docs/ddmpc_data.md, so the collector is the same everywhere; a collection that loses the
  bottle in its window is made again on the next seed), then both controllers tuned there the
  same way (:func:`tactile_servo.studies.tune.tune`: the same budget, training scenarios and
  objective), their tuned experiment files written into the point's folder and run;
* every experiment, on every seed: undisturbed; with its file's pushes; and on the push ladder,
  one push of each size at ``MapSpec.ladder_push_s`` (towards the wrist on odd seeds, the elbow
  on even ones) in a ``MapSpec.ladder_run_s`` run.

The runs are a sweep's (:mod:`tactile_servo.studies.dispatch`: each in its own process, on a local
Dask cluster bound to 127.0.0.1; started again on the same ``--out``, finished runs are kept).
Writes ``DIR/map.json`` (the summary of every point), ``DIR/map.md`` (its table) and
``DIR/phase.png`` (:mod:`tactile_servo.bench.calibration_plots`).
"""
from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tactile_servo.bench.calibration_plots import plot_phase_diagram
from tactile_servo.bench.skin_noise import configs, rolling_velocity_noise
from tactile_servo.core.bottle.ddmpc import DatasetError
from tactile_servo.core.config import ConfigError
from tactile_servo.paths import resolve_config_path
from tactile_servo.run import add_seeds_argument, run
from tactile_servo.spec.experiment import load_experiment
from tactile_servo.studies.dispatch import RunTask, cluster_client, dispatch
from tactile_servo.studies.objective import fell
from tactile_servo.studies.tune import tune
from sim_bridge.bottle.skin import ReadoutConfig
from tactile_servo.spec.arguments import COUNT, COUNT_OR_ZERO, NONNEGATIVE, WORKERS, Numbers

__all__ = ["SCALE_ONE", "CLAIMS", "MapSpec", "point_id", "point_sets", "retuned_experiments",
           "point_summary", "claims", "map_tasks", "point_fir_noise", "map_result",
           "calibration_map", "add_arguments", "main"]

READOUT = "bottle_sim.sim.skin.readout."
LAG = "bottle_sim.sim.world.arm.tracking_time_constant_s"
PUSHES = "bottle_sim.sim.world.disturbance."
# s = 1: the shipped read-out effects that pass the FIR (docs/skin_noise.md)
SCALE_ONE = {name: getattr(ReadoutConfig(), name) for name in ("creep_fraction", "row_gain_noise")}
NO_PUSHES = [f"{PUSHES}times_s=[]", f"{PUSHES}impulses_n_s=[]"]
KEPT_SHARE = 0.8  # a case is kept when the bottle stays on at least this share of the seeds
COLLECTION_ATTEMPTS = 3  # seeds a point's collection is tried on (training seeds from 101)
# the paper's claims as the map tests them (the targets of the calibration)
CLAIMS = {
    "1": "the FIR velocity's noise is at least 0.3 of the signal (Fig. 4)",
    "2": "undisturbed, the PID keeps the bottle on every seed (Fig. 7)",
    "3": "undisturbed, the DDMPC's oscillation is at most 0.7x the PID's and its command total "
         "variation at 50 Hz at most 0.5x (Fig. 8)",
    "4": "with the pushes, the DDMPC keeps the bottle on every seed and settles (5 mm) within "
         "3 s after 90 % of them, and survives pushes 1.5x the PID's on the ladder (Fig. 9)",
}
FIR_NOISE_MIN = 0.3
OSCILLATION_RATIO_MAX = 0.7
TV_RATIO_MAX = 0.5
SETTLED_SHARE_MIN = 0.9
SETTLING_MAX_S = 3.0
LADDER_RATIO_MIN = 1.5


@dataclass
class MapSpec:
    scales: list[float] = field(default_factory=lambda: [0.25, 0.5, 0.75, 1.0, 1.25])
    lags_s: list[float] = field(default_factory=lambda: [0.02, 0.03, 0.045])
    seeds: list[int] = field(default_factory=lambda: [1, 2, 3, 4, 5])
    ladder_n_s: list[float] = field(
        default_factory=lambda: [0.02, 0.03, 0.045, 0.06, 0.08, 0.1, 0.13])
    pid: str = "experiments/bottle_pid.yaml"
    ddmpc: str = "experiments/bottle_ddmpc.yaml"
    ladder_push_s: float = 3.0  # after the bottle has settled on the skin
    ladder_run_s: float = 8.0  # 5 s after the push: the settling window and some
    retune_budget: int = 0  # > 0: data collected and both controllers tuned at each point
    retune_count: int = 6  # training scenarios per tuning point
    effort_weight: float = 0.0  # the tuning objective's (tactile_servo.studies.objective)
    collect: str = "experiments/bottle_ddmpc_collect.yaml"

    def points(self) -> list[tuple[float, float]]:
        return [(s, lag) for lag in self.lags_s for s in self.scales]


def point_id(scale: float, lag_s: float) -> str:
    return f"s{scale:g}-tau{1e3 * lag_s:g}ms"


def point_sets(scale: float, lag_s: float) -> list[str]:
    """The overrides of a map point: the read-out effects at ``scale`` and the arm's lag."""
    return [f"{READOUT}{name}={value * scale:.6g}" for name, value in SCALE_ONE.items()] + \
        [f"{LAG}={lag_s:g}"]


def ladder_sets(size_n_s: float, seed: int, at_s: float) -> list[str]:
    """One push of ``size_n_s`` at ``at_s``: towards the wrist on odd seeds, the elbow on even."""
    sign = 1.0 if seed % 2 else -1.0
    return [f"{PUSHES}times_s=[{at_s:g}]", f"{PUSHES}impulses_n_s=[{sign * size_n_s:g}]"]


def _run_tasks(spec: MapSpec, exp_path: str, scale: float, lag_s: float,
               out: Path) -> list[RunTask]:
    exp = load_experiment(resolve_config_path(exp_path))
    pid = point_id(scale, lag_s)
    base = point_sets(scale, lag_s)
    cases = [("undisturbed", NO_PUSHES, None), ("pushes", [], None)]
    cases += [(f"ladder-{size:g}", None, size) for size in spec.ladder_n_s]
    tasks = []
    for case, sets, size in cases:
        for seed in spec.seeds:
            mine = ladder_sets(size, seed, spec.ladder_push_s) if size is not None else sets
            tasks.append(RunTask(
                f"{pid}-{exp.name}-{case}-seed{seed}", str(resolve_config_path(exp_path)), seed,
                tuple(base + mine), str(out / "points" / pid / exp.name / f"{case}-seed{seed}"),
                figures=False, duration_s=spec.ladder_run_s if size is not None else None,
                point={"point": pid, "experiment": exp.name, "case": case,
                       "ladder_n_s": size}))
    return tasks


def _mean(values) -> float | None:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else None


def point_summary(rows: list[dict], seeds: list[int], ladder: list[float]) -> dict:
    """One experiment at one point: its undisturbed runs, its runs with the file's pushes, the
    ladder (kept seeds per size, and the largest size up to which every rung is kept)."""
    def case(name):
        return [r for r in rows if r["task"].point["case"] == name]

    def kept(rs):
        return sum(r["status"] == "ok" and not fell(r["metrics"]) for r in rs)

    def metric(rs, key):
        return _mean(r["metrics"].get(key) for r in rs if r["status"] == "ok")

    out: dict = {}
    for name in ("undisturbed", "pushes"):
        rs = case(name)
        out[name] = {"runs": len(rs), "kept": kept(rs),
                     "failed_runs": sum(r["status"] != "ok" for r in rs),
                     "rms_position_error_m": metric(rs, "rms_position_error_m"),
                     "oscillation_rms_m": metric(rs, "oscillation_rms_m"),
                     "command_total_variation_common_rate_rad":
                         metric(rs, "command_total_variation_common_rate_rad")}
    pushes = [t for r in case("pushes") if r["status"] == "ok"
              for t in r["metrics"]["settling_time_s"]]
    settled = [t for t in pushes if t is not None and t <= SETTLING_MAX_S]
    out["pushes"]["pushes"] = len(pushes)
    out["pushes"]["settled_within_s"] = len(settled)
    need = math.ceil(KEPT_SHARE * len(seeds))
    rungs = {f"{size:g}": kept(case(f"ladder-{size:g}")) for size in ladder}
    largest = 0.0
    for size in ladder:
        if rungs[f"{size:g}"] < need:
            break
        largest = size
    out["ladder"] = {"kept_per_size": rungs, "largest_kept_n_s": largest,
                     "seeds_needed": need}
    return out


def claims(fir_noise: float | None, pid: dict | None, ddmpc: dict | None) -> dict[str, bool]:
    """Which of :data:`CLAIMS` hold at a point (a claim on a controller without runs: False)."""
    out = {"1": fir_noise is not None and fir_noise >= FIR_NOISE_MIN}
    out["2"] = bool(pid) and pid["undisturbed"]["kept"] == pid["undisturbed"]["runs"] > 0
    ok = bool(pid) and bool(ddmpc) and ddmpc["undisturbed"]["kept"] == \
        ddmpc["undisturbed"]["runs"] > 0
    if ok:
        p, d = pid["undisturbed"], ddmpc["undisturbed"]
        keys = ("oscillation_rms_m", "command_total_variation_common_rate_rad")
        ok = all(p[k] is not None and d[k] is not None for k in keys) and \
            d["oscillation_rms_m"] <= OSCILLATION_RATIO_MAX * p["oscillation_rms_m"] and \
            d[keys[1]] <= TV_RATIO_MAX * p[keys[1]]
    out["3"] = ok
    ok = bool(pid) and bool(ddmpc)
    if ok:
        d = ddmpc["pushes"]
        largest = ddmpc["ladder"]["largest_kept_n_s"]
        ok = d["kept"] == d["runs"] > 0 and d["pushes"] > 0 and \
            d["settled_within_s"] >= SETTLED_SHARE_MIN * d["pushes"] and \
            largest > 0 and largest >= LADDER_RATIO_MIN * pid["ladder"]["largest_kept_n_s"]
    out["4"] = ok
    return out


def _fir_noise(scale: float, lag_s: float) -> float | None:
    try:
        ratio = rolling_velocity_noise(*configs(point_sets(scale, lag_s))).fir_ratio
    except Exception:  # the rolling motion lost the bottle: no figure at this point
        return None
    return float(ratio) if math.isfinite(ratio) else None


def retuned_experiments(spec: MapSpec, scale: float, lag_s: float, out: Path,
                        workers: int | None, scheduler: str | None,
                        progress: bool) -> dict[str, str]:
    """The point's own controllers: the DDMPC's data collected there (the collection
    experiment's own PID, whatever the baseline's tuning; where it loses the bottle inside its
    window, again on the next seed, up to ``COLLECTION_ATTEMPTS``), then the PID and the DDMPC
    tuned there. What is on disk already is kept. Returns their tuned experiment files."""
    folder = out / "points" / point_id(scale, lag_s)
    sets = point_sets(scale, lag_s)
    dataset = folder / "collect" / "dataset.npz"
    seed = load_experiment(resolve_config_path(spec.collect)).run.seed
    for attempt in range(COLLECTION_ATTEMPTS):
        if dataset.is_file():
            break
        try:
            run(spec.collect, folder / "collect", driver="in-process", overwrite=True,
                progress=progress, sets=sets, seed=seed + attempt)
        except DatasetError as e:
            if attempt + 1 == COLLECTION_ATTEMPTS:
                raise DatasetError(f"{point_id(scale, lag_s)}: no collection kept the body "
                                   f"in its window on seeds {seed}..{seed + attempt}: {e}")
    files = {}
    for key, extra in (("pid", []), ("ddmpc", [f"ddmpc_controller.dataset_file={dataset}"])):
        experiment = spec.pid if key == "pid" else spec.ddmpc
        tuned = folder / f"{Path(experiment).stem}_tuned.yaml"
        if not tuned.is_file():
            tune(key, folder / f"tune_{key}", budget=spec.retune_budget,
                 count=spec.retune_count, workers=workers, scheduler=scheduler, write=True,
                 progress=progress, sets=sets + extra, effort_weight=spec.effort_weight,
                 write_to=folder, experiment=experiment)
        files[key] = str(tuned)
    return files


def map_tasks(spec: MapSpec, per_point: dict[str, dict[str, str]], out: Path) -> list[RunTask]:
    """Every run of the map: each point's experiments (``per_point[point id]``: key -> file)
    on every case and seed."""
    return [task for s, lag in spec.points()
            for path in per_point[point_id(s, lag)].values()
            for task in _run_tasks(spec, path, s, lag, out)]


def point_fir_noise(spec: MapSpec) -> dict[str, float | None]:
    """The FIR noise figure of every point (None where the rolling motion lost the bottle)."""
    return {point_id(s, lag): _fir_noise(s, lag) for s, lag in spec.points()}


def map_result(spec: MapSpec, per_point: dict[str, dict[str, str]],
               fir: dict[str, float | None], rows: list[dict], out: Path) -> dict:
    """The map from its runs' rows (:func:`map_tasks`, dispatched): ``DIR/map.json``,
    ``DIR/map.md`` and ``DIR/phase.png``; returns the map."""
    first = next(iter(per_point.values()))
    names = {k: load_experiment(resolve_config_path(p)).name for k, p in first.items()}
    points = []
    for s, lag in spec.points():
        pid = point_id(s, lag)
        entry = {"id": pid, "scale": s, "lag_s": lag, "sets": point_sets(s, lag),
                 "fir_noise": fir[pid], "experiments": per_point[pid], "controllers": {}}
        for key in first:
            mine = [r for r in rows if r["task"].point["point"] == pid
                    and r["task"].point["experiment"] == names[key]]
            if mine:
                entry["controllers"][key] = point_summary(mine, spec.seeds, spec.ladder_n_s)
        c = entry["controllers"]
        entry["claims"] = claims(entry["fir_noise"], c.get("pid"), c.get("ddmpc"))
        points.append(entry)
    result = {"spec": asdict(spec), "experiments": names, "claims": CLAIMS,
              "kept_share": KEPT_SHARE, "points": points}
    out.mkdir(parents=True, exist_ok=True)
    (out / "map.json").write_text(json.dumps(result, indent=2))
    (out / "map.md").write_text(markdown(result))
    plot_phase_diagram(result, out / "phase.png")
    return result


def calibration_map(spec: MapSpec, out: str | Path, workers: int | None = None,
                    scheduler: str | None = None, progress: bool = True) -> dict:
    """The map (module docstring): runs what is not on disk yet, then summarises."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    shipped = {"pid": spec.pid, "ddmpc": spec.ddmpc}
    per_point = {}
    for s, lag in spec.points():
        per_point[point_id(s, lag)] = retuned_experiments(
            spec, s, lag, out, workers, scheduler, progress) if spec.retune_budget else shipped
    fir = {}
    for s, lag in tqdm(spec.points(), desc="FIR noise", unit="point", disable=not progress):
        fir[point_id(s, lag)] = _fir_noise(s, lag)
    client, cluster = cluster_client(scheduler, workers or 2)
    try:
        tasks = map_tasks(spec, per_point, out)
        with tqdm(total=len(tasks), unit="run", desc="map", disable=not progress) as bar:
            rows = dispatch(client, tasks, out, False, bar)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return map_result(spec, per_point, fir, rows, out)


def _mm(v) -> str:
    return "-" if v is None else f"{1e3 * v:.2f}"


def _num(v, fmt="{:.2f}") -> str:
    return "-" if v is None else fmt.format(v)


def markdown(result: dict) -> str:
    """The map's table: a row per point."""
    lines = [f"Calibration map: {result['experiments']['pid']} and "
             f"{result['experiments']['ddmpc']}, seeds {result['spec']['seeds']}; a case is "
             f"kept when the bottle stays on at least {result['kept_share']:.0%} of the seeds.",
             "", "| s | tau [ms] | FIR noise | PID undisturbed kept, osc [mm], TV50 [rad] | "
             "DDMPC undisturbed kept, osc [mm], TV50 [rad] | pushes kept PID / DDMPC | DDMPC "
             "settled <= 3 s | ladder PID / DDMPC [N s] | claims 1 2 3 4 |",
             "|---|---|---|---|---|---|---|---|---|"]
    for p in result["points"]:
        c = p["controllers"]

        def und(key):
            if key not in c:
                return "not run"
            u = c[key]["undisturbed"]
            return (f"{u['kept']}/{u['runs']}, {_mm(u['oscillation_rms_m'])}, "
                    f"{_num(u['command_total_variation_common_rate_rad'])}")

        def kept(key, case):
            return f"{c[key][case]['kept']}/{c[key][case]['runs']}" if key in c else "-"

        settled = (f"{c['ddmpc']['pushes']['settled_within_s']}/{c['ddmpc']['pushes']['pushes']}"
                   if "ddmpc" in c else "-")
        ladder = " / ".join(f"{c[k]['ladder']['largest_kept_n_s']:g}" if k in c else "-"
                            for k in ("pid", "ddmpc"))
        marks = " ".join("y" if p["claims"][k] else "n" for k in sorted(p["claims"]))
        lines.append(f"| {p['scale']:g} | {1e3 * p['lag_s']:g} | {_num(p['fir_noise'])} | "
                     f"{und('pid')} | {und('ddmpc')} | {kept('pid', 'pushes')} / "
                     f"{kept('ddmpc', 'pushes')} | {settled} | {ladder} | {marks} |")
    lines += ["", "Claims:"] + [f"{k}. {v}" for k, v in result["claims"].items()]
    return "\n".join(lines) + "\n"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    d = MapSpec()
    parser.add_argument("--out", required=True, help="DIR: map.json, map.md, phase.png, runs")
    parser.add_argument("--scales", type=Numbers(NONNEGATIVE), default=d.scales,
                        help="read-out scales s (1: the shipped skin)")
    parser.add_argument("--lags", type=Numbers(NONNEGATIVE), default=d.lags_s,
                        help="arm tracking time constants [s]")
    add_seeds_argument(parser)
    parser.add_argument("--ladder", type=Numbers(NONNEGATIVE), default=d.ladder_n_s,
                        help="push sizes of the ladder [N s]")
    parser.add_argument("--pid", default=d.pid, help="the PID's experiment file")
    parser.add_argument("--ddmpc", default=d.ddmpc, help="the DDMPC's experiment file")
    parser.add_argument("--retune", type=COUNT_OR_ZERO, default=0, metavar="BUDGET",
                        help="at each point, collect the DDMPC's data there and tune both "
                             "controllers there with this run budget each (default 0: the "
                             "shipped controllers everywhere)")
    parser.add_argument("--retune-count", type=COUNT, default=d.retune_count,
                        help="training scenarios per tuning point (default 6)")
    parser.add_argument("--effort-weight", type=NONNEGATIVE, default=0.0,
                        help="the tuning objective's weight of the command's effort (tune "
                             "--effort-weight)")
    parser.add_argument("--collect", default=d.collect,
                        help="the DDMPC's collection experiment (with --retune)")
    parser.add_argument("--workers", type=WORKERS, default=None, help="local workers (default 2)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="an existing Dask scheduler instead of a local cluster")


def main(args: argparse.Namespace) -> int:
    if args.retune < 0 or args.retune_count < 1 or not args.effort_weight >= 0.0:
        raise ConfigError("--retune", args.retune, ">= 0, with --retune-count >= 1 and "
                          "--effort-weight >= 0")
    spec = MapSpec(args.scales, args.lags, args.seeds, args.ladder, args.pid, args.ddmpc,
                   retune_budget=args.retune, retune_count=args.retune_count,
                   effort_weight=args.effort_weight, collect=args.collect)
    result = calibration_map(spec, args.out, args.workers, args.scheduler)
    print((Path(args.out) / "map.md").read_text())
    held = [p["id"] for p in result["points"] if all(p["claims"].values())]
    print(f"all four claims hold at: {', '.join(held) if held else 'no point'}")
    print(f"wrote {args.out}/map.json, map.md, phase.png")
    return 0
