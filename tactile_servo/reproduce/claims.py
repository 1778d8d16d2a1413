"""The papers' claims, each scored from the runs of ``tactile-servo reproduce``.

A claim is the paper's statement (quoted, with its figure or equation), the measure that scores
it here (one sentence: what was measured and how), the target, and :func:`evaluate_claims`'s
verdict: the measured value, its spread over the runs, how many runs, whether it holds. The
runs are :mod:`tactile_servo.reproduce.plan`'s groups (``rows[group]``: each run's task,
status and metrics) and its analyses (the FIR noise, the DDMPC's predictor, the calibration
map). A run that failed counts against the claim. Pure computing: the figures are
:mod:`tactile_servo.reproduce.figures`'.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from tactile_servo.bench.calibration_map import (FIR_NOISE_MIN, LADDER_RATIO_MIN,
                                                 OSCILLATION_RATIO_MAX, SETTLED_SHARE_MIN,
                                                 SETTLING_MAX_S, TV_RATIO_MAX)
from tactile_servo.reproduce.plan import LADDER_PUSH_S
from tactile_servo.studies.objective import fell

__all__ = ["Claim", "KEEP_SHARE_MIN", "PREDICTION_ERROR_MAX", "MATCH_ERROR_MAX_M",
           "LADDER_SEEDS_SHARE", "evaluate_claims", "largest_kept_push"]

KEEP_SHARE_MIN = 0.9  # "balances": the body kept in at least this share of the scenarios
PREDICTION_ERROR_MAX = 0.3  # the DDMPC's predicted step response against the plant's (relative)
MATCH_ERROR_MAX_M = 0.003  # an accepted match within this distance of its taught pose
LADDER_SEEDS_SHARE = 0.8  # a push size is kept when the bottle stays on this share of seeds


@dataclass(frozen=True)
class Claim:
    """One row of the report (the keys of ``claims.json``)."""

    paper: str  # "000", "001" or "beyond"
    id: str
    claim: str  # the paper's statement, quoted
    source: str  # its figure, equation or section
    measure: str  # one sentence: what was measured here, and how
    target: str
    measured: float | None  # the headline number the target is about
    measured_text: str  # it, in words and units
    spread: str  # over seeds or scenarios
    runs: int  # how many runs it rests on
    holds: bool
    figures: tuple[str, ...]

    def as_dict(self) -> dict:
        d = asdict(self)
        d["figures"] = list(self.figures)
        return d


def _ok(rows: list[dict]) -> list[dict]:
    return [r for r in rows if r["status"] == "ok"]


def _kept(rows: list[dict]) -> int:
    """Runs that finished and kept their body (a failed run keeps nothing)."""
    return sum(not fell(r["metrics"]) for r in _ok(rows))


def _all_kept(rows: list[dict]) -> bool:
    """There were runs, and every one finished and kept its body."""
    return bool(rows) and _kept(rows) == len(rows)


def _values(rows: list[dict], key: str) -> np.ndarray:
    v = np.array([r["metrics"].get(key, math.nan) for r in _ok(rows)], dtype=float)
    return v[np.isfinite(v)]


def _durations(rows: list[dict]) -> str:
    """The runs' length as the metrics give it ("20 s"; "4 s and 20 s" if they differ)."""
    lengths = sorted({float(d) for d in _values(rows, "duration_s")})
    return " and ".join(f"{d:g} s" for d in lengths) or "no"


def _mean(v: np.ndarray) -> float | None:
    return float(v.mean()) if len(v) else None


def _range(v: np.ndarray, scale: float = 1.0, fmt: str = "{:.2f}", unit: str = "",
           what: str = "runs") -> str:
    if not len(v):
        return f"no {what}"
    return (f"mean {fmt.format(scale * v.mean())}{unit}, {fmt.format(scale * v.min())} .. "
            f"{fmt.format(scale * v.max())}{unit} over {len(v)} {what}")


def _ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a is not None and b not in (None, 0.0) else None


def _fmt(v: float | None, fmt: str = "{:.2f}", scale: float = 1.0) -> str:
    return "-" if v is None else fmt.format(scale * v)


def largest_kept_push(rows: list[dict], sizes: list[float], share: float) -> float:
    """The largest push size up to which every size of the ladder kept the bottle on at least
    ``share`` of its seeds (0 when the smallest did not)."""
    largest = 0.0
    for size in sizes:
        rung = [r for r in rows if r["task"].point["label"].startswith(f"push-{size:g}-")]
        if not rung or _kept(rung) < math.ceil(share * len(rung)):
            break
        largest = size
    return largest


def _claims_000(rows: dict[str, list[dict]], analyses: dict, ladder: list[float]) -> list[Claim]:
    out = []
    fir = analyses["fir"]
    ratio = fir.get("fir_ratio")
    out.append(Claim(
        "000", "fig4_velocity_noisy",
        "Even using a high-order low-pass filter (i.e., 31st-order finite impulse response "
        "low-pass filter), the estimated tactile velocity is still not usable.",
        "Sec. II-C, Fig. 4",
        "The bottle rolled along the skin by a programmed tilt (seed 1): the RMS of the noise "
        "that passes the FIR-31 velocity (eq. 3) over the RMS of the true velocity.",
        f">= {FIR_NOISE_MIN:g}", ratio, f"noise / signal {_fmt(ratio)}",
        "one rolling run", 1, ratio is not None and ratio >= FIR_NOISE_MIN,
        ("fig4_velocity.png",)))
    pid_u, ddmpc_u = rows["pid_undisturbed"], rows["ddmpc_undisturbed"]
    kept = _kept(pid_u)
    out.append(Claim(
        "000", "fig7_pid_balances_seeds",
        "a fine-tuning incremental PID controller with high gain on the derivative term and "
        "saturation managed to balance the bottle around the equilibrium",
        "Sec. IV, Fig. 7",
        f"The tuned PID, {_durations(pid_u)} runs without a push on the evaluation seeds: "
        f"runs in which the bottle never left the skin.",
        "every run", kept / len(pid_u) if pid_u else None, f"{kept} / {len(pid_u)} kept",
        _range(_values(pid_u, "oscillation_rms_m"), 1e3, unit=" mm") + " (oscillation)",
        len(pid_u), _all_kept(pid_u), ("fig7_fig8_runs.png",)))
    nop = rows["pid_eval_no_pushes"]
    kept = _kept(nop)
    share = kept / len(nop) if nop else None
    out.append(Claim(
        "000", "fig7_pid_balances_scenarios",
        "a fine-tuning incremental PID controller ... managed to balance the bottle around the "
        "equilibrium",
        "Sec. IV, Fig. 7",
        "The tuned PID on evaluation scenarios (bottle, skin noise, reference motion drawn) with "
        "their pushes removed: the share of runs that kept the bottle.",
        f">= {KEEP_SHARE_MIN:.0%}", share, f"{kept} / {len(nop)} kept",
        _range(_values(nop, "rms_position_error_m"), 1e3, unit=" mm") + " (RMS error)",
        len(nop), share is not None and share >= KEEP_SHARE_MIN, ("eval_scenarios.png",)))
    osc_p, osc_d = (_values(r, "oscillation_rms_m") for r in (pid_u, ddmpc_u))
    r_osc = _ratio(_mean(osc_d), _mean(osc_p))
    both_kept = _all_kept(pid_u) and _all_kept(ddmpc_u)
    out.append(Claim(
        "000", "fig8_less_oscillation",
        "With this gentler controller, the robotic arm moved with less oscillation, which can "
        "be observed on the tactile position error e_c.",
        "Sec. IV, Fig. 8",
        "The same undisturbed seeds, both controllers: the RMS position error in the quiet "
        "windows (oscillation), the DDMPC's mean over the PID's.",
        f"<= {OSCILLATION_RATIO_MAX:g}x, both keeping the bottle", r_osc,
        f"x{_fmt(r_osc)} ({_fmt(_mean(osc_d), scale=1e3)} mm against "
        f"{_fmt(_mean(osc_p), scale=1e3)} mm)",
        f"PID {_range(osc_p, 1e3, unit=' mm')}; DDMPC {_range(osc_d, 1e3, unit=' mm')}",
        len(pid_u) + len(ddmpc_u),
        both_kept and r_osc is not None and r_osc <= OSCILLATION_RATIO_MAX,
        ("fig7_fig8_runs.png",)))
    key = "command_total_variation_common_rate_rad"
    tv_p, tv_d = _values(pid_u, key), _values(ddmpc_u, key)
    r_tv = _ratio(_mean(tv_d), _mean(tv_p))
    out.append(Claim(
        "000", "fig8_gentler_commands",
        "It is clear that the robot joint angle command calculated using DDMPC is gentler",
        "Sec. IV, Fig. 8",
        "The same runs: the tilt command's total variation, resampled to a common 50 Hz, the "
        "DDMPC's mean over the PID's.",
        f"<= {TV_RATIO_MAX:g}x, both keeping the bottle", r_tv,
        f"x{_fmt(r_tv)} ({_fmt(_mean(tv_d))} rad against {_fmt(_mean(tv_p))} rad)",
        f"PID {_range(tv_p, unit=' rad')}; DDMPC {_range(tv_d, unit=' rad')}",
        len(pid_u) + len(ddmpc_u), both_kept and r_tv is not None and r_tv <= TV_RATIO_MAX,
        ("fig7_fig8_runs.png",)))
    pe, de = rows["pid_eval"], rows["ddmpc_eval"]
    d_falls = len(de) - _kept(de)
    out.append(Claim(
        "000", "fig9_no_fall_with_pushes",
        "Multiple disturbances injected into the system also demonstrate the robustness of the "
        "proposed controller.",
        "Sec. IV, Fig. 9",
        "The tuned DDMPC on evaluation scenarios with one to three pushes each (up to 0.045 N s): "
        "runs in which the bottle fell (the PID's on the same scenarios beside).",
        "no fall", float(d_falls),
        f"{d_falls} / {len(de)} falls (PID: {len(pe) - _kept(pe)} / {len(pe)})",
        _range(_values(de, "rms_position_error_m"), 1e3, unit=" mm") + " (DDMPC's RMS error)",
        len(de) + len(pe), bool(de) and d_falls == 0, ("fig9_pushes.png",)))

    def settled(rs):
        times = [t for r in _ok(rs) for t in r["metrics"].get("settling_time_s", [])]
        return sum(t is not None and t <= SETTLING_MAX_S for t in times), len(times)
    d_set, d_n = settled(de)
    p_set, p_n = settled(pe)
    times = np.array([t for r in _ok(de) for t in r["metrics"].get("settling_time_s", [])
                      if t is not None], dtype=float)
    never = sum(t is None for r in _ok(de) for t in r["metrics"].get("settling_time_s", []))
    share = d_set / d_n if d_n else None
    out.append(Claim(
        "000", "fig9_settles_after_pushes",
        "external manual disturbances are applied to the bottle at multiple time points, "
        "making the bottle roll on the forearm before settling down",
        "Sec. IV, Fig. 9",
        f"The same runs: the pushes after which the DDMPC brought the bottle back into a 5 mm "
        f"band around the set point within {SETTLING_MAX_S:g} s (each push's settling time).",
        f">= {SETTLED_SHARE_MIN:.0%} of the pushes", share,
        f"{d_set} / {d_n} pushes ({_fmt(share, '{:.0f}', 100)} %; PID {p_set} / {p_n})",
        f"DDMPC's settling times {_range(times, unit=' s', what='pushes')}; {never} never "
        f"settled"
        f" (over {len(de)} scenarios)", len(de), share is not None and share >= SETTLED_SHARE_MIN,
        ("fig9_pushes.png",)))
    lp, ld = rows["pid_ladder"], rows["ddmpc_ladder"]
    big_p = largest_kept_push(lp, ladder, LADDER_SEEDS_SHARE)
    big_d = largest_kept_push(ld, ladder, LADDER_SEEDS_SHARE)
    r_lad = _ratio(big_d, big_p) if big_p > 0 else (math.inf if big_d > 0 else None)
    out.append(Claim(
        "000", "robust_push_ladder",
        "The real experiment demonstrates the superior robustness of the proposed approach",
        "Abstract, Fig. 9",
        f"One push {LADDER_PUSH_S:g} s into a run, of each size of a ladder "
        f"({', '.join(f'{s:g}' for s in ladder)} N s), on each seed: the largest size up to "
        f"which every size kept the bottle on "
        f"{LADDER_SEEDS_SHARE:.0%} of the seeds, the DDMPC's over the PID's.",
        f">= {LADDER_RATIO_MIN:g}x", None if r_lad is None or math.isinf(r_lad) else r_lad,
        f"x{_fmt(r_lad)} (DDMPC {big_d:g} N s, PID {big_p:g} N s)",
        f"kept per size: DDMPC {_rung_text(ld, ladder)}; PID {_rung_text(lp, ladder)}",
        len(lp) + len(ld), r_lad is not None and r_lad >= LADDER_RATIO_MIN,
        ("push_ladder.png",)))
    mass = rows["ddmpc_mass"]
    kept = _kept(mass)
    masses = sorted({r["task"].point["label"].split("-")[1] for r in mass})
    out.append(Claim(
        "000", "weight_not_given",
        "the weight of the bottle is not given in the DDMPC, as the past data contains the "
        "information of the whole system",
        "Sec. IV",
        f"The DDMPC with its data of the 0.5 kg bottle, balancing {' and '.join(masses)} kg "
        f"bottles through the file's three pushes: runs that kept the bottle.",
        "every run", kept / len(mass) if mass else None, f"{kept} / {len(mass)} kept",
        _range(_values(mass, "rms_position_error_m"), 1e3, unit=" mm") + " (RMS error)",
        len(mass), _all_kept(mass), ("mass.png",)))
    law = analyses["law"]
    err, share = law.get("prediction_error"), law.get("collector_share")
    out.append(Claim(
        "000", "data_contain_the_system",
        "the past data contains the information of the whole system",
        "Sec. III, eq. (5)-(7)",
        "The DDMPC's prediction from its Hankel data of the position's response to a 5 mrad "
        "tilt step, against the plant's measured on the simulator (relative RMS error; how "
        "much of the data's input the collecting PID's law explains beside).",
        f"<= {PREDICTION_ERROR_MAX:g}", err,
        f"error {_fmt(err)} (collector's share {_fmt(share, '{:.0f}', 100)} %)",
        f"plant step averaged over {law.get('plant_seeds', 0)} seeds",
        int(law.get("plant_seeds", 0)), err is not None and err <= PREDICTION_ERROR_MAX,
        ("predictor.png",)))
    return out


def _rung_text(rows: list[dict], sizes: list[float]) -> str:
    cells = []
    for size in sizes:
        rung = [r for r in rows if r["task"].point["label"].startswith(f"push-{size:g}-")]
        cells.append(f"{size:g}: {_kept(rung)}/{len(rung)}")
    return ", ".join(cells)


def _pad_completed(rows: list[dict]) -> int:
    return sum(bool(r["metrics"].get("completed")) for r in _ok(rows))


def _claims_001(rows: dict[str, list[dict]]) -> list[Claim]:
    out = []
    for k, fig in (("1", "Fig. 7"), ("2", "Fig. 9")):
        rs = rows[f"jacobian_object{k}"]
        done = _pad_completed(rs)
        matched = _values(rs, "steps_matched")
        total = _values(rs, "steps_total")
        ncc = [r["metrics"]["ncc_at_switch"]["min"] for r in _ok(rs)
               if r["metrics"].get("ncc_at_switch")]
        out.append(Claim(
            "001", f"object{k}_every_step",
            "The experiment will not accomplish until all the steps match ... the step will "
            "increase 1 until all desired steps are attained.",
            f"Sec. IV, {fig}",
            f"The servo with the dynamic Jacobian (eq. 11-12) on object {k}, from 2 mm beside "
            f"the taught start on each seed: runs that matched every taught step at NCC >= 0.9.",
            "every run", done / len(rs) if rs else None,
            f"{done} / {len(rs)} runs matched all "
            f"{int(total.max()) if len(total) else 0} steps",
            f"steps matched {_range(matched, fmt='{:.0f}')}; lowest NCC at a switch "
            f"{_fmt(min(ncc) if ncc else None, '{:.3f}')}", len(rs),
            bool(rs) and done == len(rs), ("pad_steps.png", "pad_images.png")))
    dyn = rows["jacobian_object1"] + rows["jacobian_object2"]
    fix = rows["fixed_object1"] + rows["fixed_object2"]
    fixed_done = _pad_completed(fix)
    y_dyn, y_fix = _values(dyn, "tracked_y_m"), _values(fix, "tracked_y_m")
    out.append(Claim(
        "001", "fixed_jacobian_stays_local",
        "the conventional tactile servo with the fixed tactile Jacobian can only operate in "
        "the specified region, which is the area for acquiring the robot movement and the "
        "tactile information",
        "Sec. I, Fig. 2",
        "The same runs with the start region's probe Jacobian (eq. 13-20) held fixed: runs "
        "that matched every step, and how far along y each run tracked the taught path.",
        "no fixed run completes; the dynamic tracks farther", float(fixed_done),
        f"fixed: {fixed_done} / {len(fix)} completed, tracked {_fmt(_mean(y_fix), '{:.1f}', 1e3)}"
        f" mm; dynamic {_fmt(_mean(y_dyn), '{:.1f}', 1e3)} mm",
        f"fixed {_range(y_fix, 1e3, '{:.1f}', ' mm')}; "
        f"dynamic {_range(y_dyn, 1e3, '{:.1f}', ' mm')}",
        len(fix) + len(dyn), bool(fix) and fixed_done == 0 and len(y_dyn) > 0 and len(y_fix) > 0
        and float(y_dyn.mean()) > float(y_fix.max()), ("fig2_range.png",)))
    ratios = np.array([r["metrics"]["time_to_complete_s"] / r["metrics"]["teach_duration_s"]
                       for r in _ok(dyn) if r["metrics"].get("completed")], dtype=float)
    med = float(np.median(ratios)) if len(ratios) else None
    out.append(Claim(
        "001", "slower_than_the_teach",
        "performance time is another critical issue for this proposed method ... To complete "
        "the experiment, both of them take more than 50 sec.",
        "Sec. V, Figs. 7 and 9",
        "The completed runs on objects 1 and 2: the time to match every step over the "
        "duration of the taught motion (the paper's teach time is not given; its servo took "
        "longer than its motion).",
        "median >= 1 (slower than the teach)", med, f"median x{_fmt(med)}",
        _range(ratios, fmt="{:.2f}") if len(ratios) else "no completed run", len(ratios),
        med is not None and med >= 1.0, ("pad_steps.png",)))
    return out


def _claims_beyond(rows: dict[str, list[dict]], analyses: dict) -> list[Claim]:
    out = []
    for k in ("1", "2", "3"):
        rs = rows[f"jacobian_object{k}_eval"]
        done = _pad_completed(rs)
        errors = np.array([r["metrics"]["path_error_m"]["max"] for r in _ok(rs)
                           if r["metrics"].get("completed") and r["metrics"].get("path_error_m")],
                          dtype=float)
        good = int(np.sum(errors <= MATCH_ERROR_MAX_M))
        share = good / len(rs) if rs else None
        out.append(Claim(
            "beyond", f"object{k}_perturbed_starts",
            "(beyond paper 001: its servo from starts and read-outs it was not taught on"
            + (", on an object the tuning never saw)" if k == "3" else ")"),
            "paper 001, Sec. IV",
            f"The shipped servo on object {k}'s evaluation scenarios (start up to 5 mm, 0.5 mm "
            f"and 20 mrad off, the read-out from half to twice nominal): runs that matched every "
            f"step with every accepted match within {1e3 * MATCH_ERROR_MAX_M:g} mm of its taught "
            f"pose.",
            f">= {KEEP_SHARE_MIN:.0%} of the runs", share,
            f"{good} / {len(rs)} ({done} completed)",
            f"largest match error {_range(errors, 1e3, unit=' mm')}" if len(errors)
            else "no completed run", len(rs), share is not None and share >= KEEP_SHARE_MIN,
            ("pad_eval.png",)))
    bp, bd = rows["ball_pid_eval"], rows["ball_ddmpc_eval"]
    kp, kd = _kept(bp), _kept(bd)
    out.append(Claim(
        "beyond", "ball_two_dimensions",
        "(beyond paper 000: a ball rolling in two dimensions on the forearm skin, the DDMPC "
        "with two inputs and four outputs against a two-axis PID)",
        "paper 000, eq. (5)-(10) with m = 2",
        "Both controllers, tuned the same way, on the ball's evaluation scenarios with their "
        "pushes in different directions: runs that kept the ball.",
        "every run, both", (kp + kd) / (len(bp) + len(bd)) if bp or bd else None,
        f"DDMPC {kd} / {len(bd)}, PID {kp} / {len(bp)} kept",
        f"RMS distance DDMPC {_range(_values(bd, 'rms_position_error_m'), 1e3, unit=' mm')}; "
        f"PID {_range(_values(bp, 'rms_position_error_m'), 1e3, unit=' mm')}",
        len(bp) + len(bd), _all_kept(bp) and _all_kept(bd),
        ("ball_ddmpc.png", "ball_pid.png")))
    points = analyses["map"]["points"]
    held = [p["id"] for p in points if all(p["claims"].values())]
    per = "; ".join(f"s = {p['scale']:g}: " + " ".join(k for k, v in sorted(p["claims"].items())
                                                        if v) for p in points)
    out.append(Claim(
        "beyond", "one_calibration_for_all",
        "(beyond both papers: a simulation is faithful when all of paper 000's observations "
        "hold at once)",
        "paper 000, Figs. 4, 7, 8, 9",
        "The shipped controllers on a map over the skin's read-out effects (scale s; 0.6 is "
        "the shipped skin) and the arm's lag, fewer seeds and ladder sizes than above: the "
        "points where claims 1-4 of the calibration map hold together.",
        ">= 1 point", float(len(held)),
        f"{len(held)} of {len(points)} points" + (f" ({', '.join(held)})" if held else ""),
        f"claims holding per point: {per}",
        int(analyses["map_runs"]), bool(held), ("phase.png",)))
    return out


def evaluate_claims(rows: dict[str, list[dict]], analyses: dict, ladder_n_s: list[float],
                    papers: tuple[str, ...] = ("000", "001", "beyond")) -> list[Claim]:
    """The verdict of every claim of ``papers`` (the report's rows, in order: paper 000, 001,
    beyond)."""
    out = []
    if "000" in papers:
        out += _claims_000(rows, analyses, ladder_n_s)
    if "001" in papers:
        out += _claims_001(rows)
    if "beyond" in papers:
        out += _claims_beyond(rows, analyses)
    return out
