"""``tactile-servo ddmpc-law``: what a DDMPC experiment's controller has learned from its data.

For the DDMPC of an experiment file (the bottle's ``ddmpc_controller`` or the ball's
``ball_ddmpc_controller``, with ``--set`` overrides), it prints and writes (``--out``):

* the **dataset**: its source, and how much of its input the collector's law explains, with the
  Hankel matrices' rank and conditioning (:mod:`tactile_servo.core.bottle.dataset_quality`);
* the **law**: the QP's first input as gains on the past window while no limit is active, and its
  frequency response from each output (the noise gain in 3-8 Hz, where the skin's FIR velocity
  is noisier than the signal) (:func:`tactile_servo.core.bottle.ddmpc_law.unconstrained_law`);
* the **weights**: how much the law moves when each is multiplied by ten;
* the **predictor against the plant**: the data's prediction of the outputs after an input step
  from rest, against the simulated plant's, measured as the difference of paired runs (the same
  seed with and without the step, the forearm level and the body at rest at its reference,
  averaged over ``--plant-seeds`` noise realisations), the features as measured and the truth;
* the **closed-loop modes**: the law with a plant fitted to a run (``--run DIR``, or the
  experiment run in process without its pushes): an ARX model of the true positions from the
  inputs, the features' FIR velocity of them (the measured outputs' structure without their
  noise, which closed-loop data feed back into the input).

The plant-step seeds (``PLANT_SEEDS``) are neither training nor evaluation seeds.
"""
from __future__ import annotations

import argparse
import json
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tactile_servo.analysis.bottle import run_series
from tactile_servo.analysis.ddmpc_law_plots import plot_law
from tactile_servo.analysis.ddmpc_dataset import DatasetSpec, pairs_from_run
from tactile_servo.core.bottle.dataset_quality import dataset_quality
from tactile_servo.core.bottle.ddmpc_law import (closed_loop_modes, fit_arx, predicted_response,
                                                 unconstrained_law, weight_sensitivity)
from tactile_servo.core.bottle.velocity import fir_lowpass
from tactile_servo.core.config import ConfigError
from tactile_servo.paths import resolve_config_path
from tactile_servo.run import run
from tactile_servo.run.in_process import FEATURES, FOREARM_CONTROLLERS, FOREARM_WORLDS, IK
from tactile_servo.run.in_process import BottleChain
from tactile_servo.run.lifecycle import run_overrides
from tactile_servo.spec.bottle_nodes import ForearmIkParams, TactileFeaturesParams
from tactile_servo.spec.experiment import Experiment, load_experiment, parse_sets
from tactile_servo.spec.arguments import COUNT, POSITIVE, SECONDS

__all__ = ["PLANT_SEEDS", "NO_PUSHES", "LawReport", "controller_of", "plant_step_response",
           "law_report", "add_arguments", "main"]

PLANT_SEEDS = 1001  # the plant's step is measured on seeds from here on
NO_PUSHES = {"bottle_sim": ("sim.world.disturbance.times_s=[]",
                            "sim.world.disturbance.impulses_n_s=[]"),
             "ball_sim": ("sim.world.disturbance.times_s=[]",
                          "sim.world.disturbance.impulses_x_n_s=[]",
                          "sim.world.disturbance.impulses_y_n_s=[]")}
FREQUENCIES_HZ = (0.5, 1.0, 2.0, 3.0, 5.0, 8.0)
NOISE_BAND_HZ = (3.0, 8.0)
PLOT_HZ = np.geomspace(0.1, 60.0, 120)


def _no_pushes(exp: Experiment) -> list[str]:
    return [f"{exp.run.simulator}.{s}" for s in NO_PUSHES[exp.run.simulator]]


def controller_of(exp: Experiment, sets: list[str]):
    """(node name, the DDMPC servo; its QP is ``.mpc``) of the experiment's DDMPC node."""
    nodes = [n for n in exp.nodes if n in FOREARM_CONTROLLERS and "ddmpc" in n]
    if len(nodes) != 1:
        raise ConfigError("experiment.nodes", exp.nodes, "one DDMPC controller node "
                          "(ddmpc_controller or ball_ddmpc_controller)")
    params_type, build = FOREARM_CONTROLLERS[nodes[0]]
    params = exp.config(nodes[0], params_type, sets=parse_sets(list(sets), exp))
    return nodes[0], build(params)


def plant_step_response(exp: Experiment, sets: list[str], amplitude_rad: float, samples: int,
                        seeds: int, step_at_s: float = 1.0, every: int = 1,
                        progress: bool = True) -> dict:
    """The simulated plant's response to an input step on the first input (the pitch) from
    rest: ``measured`` (samples, p) the features as the DDMPC sees them (position relative to
    the start, velocity), ``truth`` the contact's true position and velocity, each the mean over
    ``seeds`` paired runs (step minus no step), sample ``k`` the ``k + 1``-th after the step
    took effect in the controller's convention (the input in force before it), at the
    controller's rate: every ``every``-th feature frame."""
    two = exp.run.simulator == "ball_sim"
    sim_type, simulation = FOREARM_WORLDS[exp.run.simulator]
    measured, truth = [], []
    for seed in tqdm(range(PLANT_SEEDS, PLANT_SEEDS + seeds), desc="plant step",
                     disable=not progress, leave=False):
        overrides = run_overrides(exp, seed=seed, duration_s=step_at_s + 1.0, realtime=False,
                                  sets=list(sets) + _no_pushes(exp), bag=None)
        pair = []
        for amplitude in (0.0, amplitude_rad):
            chain = BottleChain(exp.config(exp.run.simulator, sim_type, "sim.", sets=overrides),
                                exp.config(FEATURES, TactileFeaturesParams, sets=overrides),
                                exp.config(IK, ForearmIkParams, sets=overrides), simulation)
            rows = []
            try:
                while len(rows) < samples * every + 1:
                    r, f = chain.sense()
                    if f is None:
                        continue
                    alpha = amplitude if f.stamp_s >= step_at_s else 0.0
                    chain.act(alpha, f.stamp_s, roll=0.0 if two else None)
                    t = r.truth
                    row = (f.stamp_s, f.position_m, f.velocity_m_s, t.position_m, t.velocity_m_s)
                    if two:
                        row += (f.lateral_m, f.lateral_velocity_m_s, t.lateral_m,
                                t.lateral_velocity_m_s)
                    if f.stamp_s >= step_at_s:
                        rows.append(row)
            finally:
                chain.close()
            # the step is in force before row 1; the controller samples every `every` frames
            pair.append(np.array(rows[1:])[every - 1::every][:samples])
        difference = pair[1] - pair[0]
        if two:
            measured.append(difference[:, [1, 2, 5, 6]])
            truth.append(difference[:, [3, 4, 7, 8]])
        else:
            measured.append(difference[:, [1, 2]])
            truth.append(difference[:, [3, 4]])
    m, t = np.array(measured), np.array(truth)
    return {"measured": m.mean(axis=0), "measured_se": m.std(axis=0) / np.sqrt(len(m)),
            "truth": t.mean(axis=0), "seeds": seeds, "amplitude_rad": amplitude_rad,
            "rate_hz": 1.0 / float(np.median(np.diff(pair[0][:, 0])))}


def relative_error(predicted: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Per output: RMS of the difference over RMS of the reference (over the samples)."""
    rms = np.sqrt(np.mean(reference ** 2, axis=0))
    return np.sqrt(np.mean((predicted - reference) ** 2, axis=0)) / np.where(rms > 0, rms, 1.0)


@dataclass
class LawReport:
    node: str
    dataset: dict
    law: dict
    weights: dict
    predictor: dict | None
    modes: dict | None

    def as_dict(self) -> dict:
        return {"node": self.node, "dataset": self.dataset, "law": self.law,
                "weights": self.weights, "predictor": self.predictor, "modes": self.modes}


def _modes(exp: Experiment, sets: list[str], servo, law, run_dir: str | None,
           duration_s: float, order: int, progress: bool) -> dict:
    """The closed-loop modes with an ARX plant fitted to a run's true positions (relative to
    the references)."""
    mpc = servo.mpc
    if run_dir is None:
        undisturbed = list(sets) + _no_pushes(exp)
        with tempfile.TemporaryDirectory() as folder:
            run(exp.path, folder, driver="in-process", duration_s=duration_s, sets=undisturbed,
                progress=progress)
            series = run_series(folder)
        source = f"in-process run of {exp.name}, {duration_s:g} s without pushes"
    else:
        series = run_series(run_dir)
        source = str(run_dir)
    two = mpc.m == 2
    cfg = servo.config
    lost = series.t_features[~series.in_contact.astype(bool)]
    lost = lost[lost > 0.5]
    # a run that lost the body is fitted up to just before
    end_s = float(lost[0]) - 0.1 if len(lost) else float("inf")
    spec = DatasetSpec(sample_every=cfg.sample_every, outputs=mpc.p, inputs=mpc.m,
                       reference_m=cfg.reference_m, start_s=0.5, end_s=end_s)
    u, _, stamps = pairs_from_run(series, spec, source)
    truth = [np.interp(stamps, series.t_truth, series.c_true) - cfg.reference_m]
    if two:
        truth.append(np.interp(stamps, series.t_truth, series.l_true)
                     - cfg.reference_lateral_m)
    positions = np.column_stack(truth)
    plant = fit_arx(u, positions, order, order)
    velocity = exp.config(FEATURES, TactileFeaturesParams, sets=parse_sets(list(sets), exp)
                          ).velocity
    taps = fir_lowpass(velocity.fir_order, velocity.fir_cutoff_hz, velocity.nominal_rate_hz)
    modes = closed_loop_modes(law, plant, taps)
    slow = [m for m in modes if m.frequency_hz < 20.0][:4]
    return {"source": source, "arx_order": order, "fit": plant.fit.tolist(),
            "least_damped": [{"frequency_hz": m.frequency_hz, "damping": m.damping}
                             for m in slow]}


def law_report(experiment: str, sets: list[str] = (), amplitude_rad: float = 0.005,
               plant_seeds: int = 6, run_dir: str | None = None, run_duration_s: float = 10.0,
               arx_order: int = 10, plant: bool = True, modes: bool = True,
               progress: bool = True) -> LawReport:
    exp = load_experiment(resolve_config_path(experiment))
    node, servo = controller_of(exp, list(sets))
    mpc = servo.mpc
    data = mpc.dataset
    N = min(mpc.config.data_length, len(data.u))
    quality = dataset_quality(data.u[-N:], data.y[-N:], mpc.n, mpc.L).as_dict()
    dataset = {"source": data.source, "samples": N, "order": mpc.n, "rate_hz": data.rate_hz,
               "eps_bar": data.eps_bar.tolist(), "quality": quality}
    law = unconstrained_law(mpc)
    response = law.frequency_response(np.array(FREQUENCIES_HZ))
    law_dict = {"input_gains": law.input_gains.tolist(), "output_gains": law.output_gains.tolist(),
                "frequencies_hz": list(FREQUENCIES_HZ),
                "gain_per_output": np.abs(response).tolist(),  # (F, m, p)
                "noise_band_hz": list(NOISE_BAND_HZ),
                "noise_band_gain": law.band_gain(*NOISE_BAND_HZ).tolist(),
                "response_hz": PLOT_HZ.tolist(),
                "response_gain": np.abs(law.frequency_response(PLOT_HZ)).tolist()}
    predictor = None
    if plant:
        step = np.zeros((mpc.L, mpc.m))
        step[:, 0] = amplitude_rad
        predicted = predicted_response(mpc, step)
        sim = plant_step_response(exp, list(sets), amplitude_rad, mpc.L, plant_seeds,
                                  every=servo.config.sample_every, progress=progress)
        if not math.isclose(sim["rate_hz"], data.rate_hz, rel_tol=0.02):
            raise ConfigError(f"{node}.dataset_file", data.source,
                              f"data at the controller's rate ({sim['rate_hz']:.4g} Hz): "
                              f"they are at {data.rate_hz:.4g} Hz")
        predictor = {"amplitude_rad": amplitude_rad, "samples": mpc.L,
                     "predicted": predicted.tolist(), "plant_measured": sim["measured"].tolist(),
                     "plant_measured_se": sim["measured_se"].tolist(),
                     "plant_truth": sim["truth"].tolist(), "plant_seeds": plant_seeds,
                     "relative_error_measured": relative_error(predicted,
                                                               sim["measured"]).tolist(),
                     "relative_error_truth": relative_error(predicted, sim["truth"]).tolist()}
    mode_dict = _modes(exp, list(sets), servo, law, run_dir, run_duration_s, arx_order,
                       progress) if modes else None
    return LawReport(node, dataset, law_dict, weight_sensitivity(mpc), predictor, mode_dict)


def print_report(r: LawReport) -> None:
    d, q = r.dataset, r.dataset["quality"]
    print(f"{r.node}: dataset {d['samples']} samples at {d['rate_hz']:g} Hz, n = {d['order']}; "
          f"{d['source']}")
    print(f"  the collector's law explains {100 * q['collector_share']:.0f} % of the input "
          f"increments' variance; "
          f"input Hankel rank {q['input_hankel_rank']} of {q['input_hankel_rank_needed']}, "
          f"inverse condition {q['input_hankel_inverse_condition']:.2e} (joint data "
          f"{q['data_hankel_inverse_condition']:.2e})")
    gains = np.array(r.law["gain_per_output"])  # (F, m, p)
    m, p = gains.shape[1], gains.shape[2]
    n = r.dataset["order"]
    ku = np.array(r.law["input_gains"]).reshape(m, n, m)
    ky = np.array(r.law["output_gains"]).reshape(m, n, p)
    print(f"  law (limits inactive): the next input from the past {n} samples, oldest first")
    for i in range(m):
        for j in range(m):
            print(f"    input {i} <- input {j}:  " + "  ".join(f"{g:+8.4f}" for g in ku[i, :, j]))
        for j in range(p):
            print(f"    input {i} <- output {j}: " + "  ".join(f"{g:+8.4f}" for g in ky[i, :, j]))
    names = ["position [rad/m]", "velocity [rad/(m/s)]"] * (p // 2)
    freqs = "  ".join(f"{f:>6g}" for f in r.law["frequencies_hz"])
    print(f"  its gain from each output to the input at {freqs} Hz")
    band = np.array(r.law["noise_band_gain"])
    for i in range(m):
        for j in range(p):
            row = "  ".join(f"{g:6.3f}" for g in gains[:, i, j])
            print(f"    input {i} <- output {j} {names[j]:<21} {row}   3-8 Hz: {band[i, j]:.3f}")
    print("  weights x10, the law's relative change:")
    for name, w in r.weights.items():
        print(f"    {name:<15} " + ("0 (off)" if w["off"] else
                                    f"{w['value']:<10.4g} {w['law_change']:.3f}"))
    if r.predictor:
        pr = r.predictor
        pred, meas, truth = (np.array(pr[k]) for k in ("predicted", "plant_measured",
                                                       "plant_truth"))
        picks = sorted({min(k, pr["samples"] - 1) for k in (0, 9, 24, pr["samples"] - 1)})
        print(f"  input step of {1e3 * pr['amplitude_rad']:g} mrad from rest (plant: "
              f"{pr['plant_seeds']} paired runs), position [mm] after samples "
              + ", ".join(str(k + 1) for k in picks) + ":")
        for label, series in (("data predict", pred), ("plant, measured", meas),
                              ("plant, truth", truth)):
            print(f"    {label:<16} " + "  ".join(f"{1e3 * series[k, 0]:+7.3f}" for k in picks))
        print("  prediction error (RMS over the horizon / the plant's RMS), per output: "
              + ", ".join(f"{e:.2f}" for e in pr["relative_error_measured"])
              + " against the plant as measured; "
              + ", ".join(f"{e:.2f}" for e in pr["relative_error_truth"]) + " against its truth")
    if r.modes:
        md = r.modes
        print(f"  closed-loop modes (plant: ARX {md['arx_order']} on {md['source']}), least "
              "damped: " + ", ".join(f"{x['frequency_hz']:.2f} Hz ({x['damping']:.2f})"
                                     for x in md["least_damped"]))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiment", nargs="?", default="experiments/bottle_ddmpc.yaml",
                        help="a DDMPC experiment file (default: bottle_ddmpc.yaml)")
    parser.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="override a parameter (repeatable)")
    parser.add_argument("--amplitude", type=POSITIVE, default=0.005,
                        help="the input step [rad] (default 0.005)")
    parser.add_argument("--plant-seeds", type=COUNT, default=6,
                        help="paired runs the plant's step is averaged over (default 6)")
    parser.add_argument("--run", help="a run folder (bag or series) to fit the plant to "
                                      "(default: the experiment in process, no pushes)")
    parser.add_argument("--run-duration", type=SECONDS, default=10.0,
                        help="sim seconds of that run (default 10)")
    parser.add_argument("--arx-order", type=COUNT, default=10, help="the plant's ARX order")
    parser.add_argument("--no-plant", action="store_true", help="skip the plant's step")
    parser.add_argument("--no-modes", action="store_true", help="skip the closed-loop modes")
    parser.add_argument("--out", help="folder for law.json and law.png")


def main(args: argparse.Namespace) -> int:
    for name in ("amplitude", "run_duration"):
        if not getattr(args, name) > 0:
            raise ConfigError(f"--{name.replace('_', '-')}", getattr(args, name), "> 0")
    for name in ("plant_seeds", "arx_order"):
        if getattr(args, name) < 1:
            raise ConfigError(f"--{name.replace('_', '-')}", getattr(args, name), ">= 1")
    report = law_report(args.experiment, args.set, args.amplitude, args.plant_seeds, args.run,
                        args.run_duration, args.arx_order, not args.no_plant, not args.no_modes)
    print_report(report)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "law.json").write_text(json.dumps(report.as_dict(), indent=2))
        plot_law(report.as_dict(), out / "law.png")
        print(f"wrote {out / 'law.json'} and {out / 'law.png'}")
    return 0

