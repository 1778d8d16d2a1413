"""Cut a DDMPC dataset (Algorithm 1, step 1) out of a recorded collection run.

The collection run (``config/experiments/bottle_ddmpc_collect.yaml``) has the PID hold the bottle
at the DDMPC's control rate with a PRBS added to its command. From its bag this module takes,
at every control instant, the measured features ``y = (c - c_ref, c_dot)`` and the tilt command in
force before the instant (the :class:`tactile_servo.core.bottle.ddmpc.Dataset` convention); for
the ball (two inputs) ``y = (c - c_ref, c_dot, l - l_ref, l_dot)`` and ``u = (pitch, roll)``,
estimates the noise bound ``eps_bar`` and checks persistency of excitation. No ROS import
(reading a bag needs the ROS message packages). ``tactile-servo dataset BAG --out FILE`` cuts one
from a bag.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from tactile_servo.analysis.bottle import BottleSeries, series_from_bag
from tactile_servo.analysis.provenance import run_source
from tactile_servo.analysis.recording import read_description
from tactile_servo.core.bottle.dataset_quality import dataset_quality
from tactile_servo.core.bottle.ddmpc import Dataset, DatasetError
from tactile_servo.core.bottle.hankel import persistency_rank
from tactile_servo.core.bottle.system_order import estimate_order
from tactile_servo.spec.run_description import DescriptionError
from tactile_servo.spec.arguments import (COUNT, COUNT_OR_ZERO, FINITE, METRES, SECONDS,
                                          SECONDS_OR_ZERO)

__all__ = ["DatasetSpec", "pairs_from_series", "pairs_from_run", "pairs_from_bag",
           "estimate_noise_bound", "dataset_from_run", "dataset_from_bag", "quality_summary",
           "add_arguments", "main"]


@dataclass
class DatasetSpec:
    sample_every: int = 2  # feature samples per control instant (the controllers' sample_every)
    order: int = 0  # n; 0: estimated from the data (core.system_order)
    outputs: int = 2  # p: 2 = (c, c_dot), 1 = c
    reference_m: float = 0.13
    start_s: float = 0.0  # window of the run used, sim time
    end_s: float = float("inf")
    inputs: int = 1  # m: 1 = the tilt; 2 = pitch and roll (outputs then 4)
    reference_lateral_m: float = 0.0
    used_samples: int = 0  # N the controller uses (the newest), for the quality; 0: all
    outputs_from: str = "features"  # or "truth": the contact's ground truth (a diagnostic)


def estimate_noise_bound(y: np.ndarray) -> np.ndarray:
    """Per-channel noise bound ``eps_bar = 3 std(second difference) / sqrt(6)``: the second
    difference of white noise of std s has std s sqrt(6), while a smooth signal's is its
    acceleration times dt^2 (0.04 mm at 150 Hz for 1 m/s^2, below the skin's noise)."""
    d2 = np.diff(np.asarray(y, dtype=float), 2, axis=0)
    return 3.0 * d2.std(axis=0) / np.sqrt(6.0)


def pairs_from_series(stamps: np.ndarray, position: np.ndarray, velocity: np.ndarray,
                      contact: np.ndarray, command: np.ndarray, spec: DatasetSpec,
                      lateral: np.ndarray | None = None,
                      lateral_velocity: np.ndarray | None = None):
    """(u (N, m), y (N, p), instant stamps (N,)) from per-frame series: feature stamp, position,
    velocity, in-contact flag, and the command answering that frame ((k,) tilt or (k, 2) pitch
    and roll, with the lateral position and velocity for the second pair of outputs).

    The control instants are every ``sample_every``-th frame, in the phase where the command
    changes (a controller at a reduced rate holds its command in between).
    """
    d = spec.sample_every
    command = np.asarray(command, dtype=float).reshape(len(command), -1)
    changes = np.any(np.abs(np.diff(command, axis=0)) > 0, axis=1)
    phase = int(np.argmax([changes[(np.arange(len(changes)) + 1) % d == k].sum()
                           for k in range(d)])) if d > 1 else 0
    idx = np.arange(phase, len(stamps), d)
    idx = idx[(stamps[idx] >= spec.start_s) & (stamps[idx] <= spec.end_s)]
    idx = idx[idx >= d]  # each instant needs the command of the previous one
    if not idx.size:
        raise DatasetError(f"no control instant in the window ({spec.start_s:g}, "
                           f"{spec.end_s:g}) s of a run of {len(stamps)} frames: a longer run, "
                           f"or another window")
    if not np.all(contact[idx]):
        lost = stamps[idx][~contact[idx].astype(bool)]
        raise DatasetError(f"the body (bottle, ball) was not in contact at {len(lost)} control "
                           f"instants (first at t = {lost[0]:.3f} s): choose a window without "
                           f"them")
    u = command[idx - d]
    if spec.inputs == 2:
        y = np.stack([position[idx] - spec.reference_m, velocity[idx],
                      lateral[idx] - spec.reference_lateral_m, lateral_velocity[idx]], axis=1)
        return u, y, stamps[idx]
    y = np.stack([position[idx] - spec.reference_m, velocity[idx]], axis=1)[:, :spec.outputs]
    return u, y, stamps[idx]


def pairs_from_bag(bag: str | Path, spec: DatasetSpec):
    """(u, y, instant stamps) of a recorded run: :func:`pairs_from_run` on its bag's series."""
    return pairs_from_run(series_from_bag(bag), spec, str(bag))


def pairs_from_run(s: BottleSeries, spec: DatasetSpec, source: str):
    """(u, y, instant stamps) of a run's :class:`~tactile_servo.analysis.bottle.BottleSeries`:
    :func:`pairs_from_series` on its features and tilt commands (joined by stamp)."""
    if len(s.t_features) == 0 or len(s.t_tilt) == 0:
        raise DatasetError(f"{source}: no /tactile/features or /controller/forearm_tilt messages")
    commands = s.alpha if spec.inputs == 1 else np.column_stack([s.alpha, s.roll])
    if spec.inputs == 2 and not np.all(np.isfinite(s.roll)):
        raise DatasetError(f"{source}: two inputs asked, but the tilt commands carry no roll")
    command_by_stamp = dict(zip(np.round(s.t_tilt, 9), commands))
    keep = np.array([round(t, 9) in command_by_stamp for t in s.t_features])
    stamps = s.t_features[keep]
    command = np.array([command_by_stamp[round(t, 9)] for t in stamps])
    position, velocity = s.c_meas[keep], s.v_meas[keep]
    lateral = (s.l_meas[keep], s.vl_meas[keep]) if spec.inputs == 2 else (None, None)
    if spec.outputs_from == "truth":
        def truth(x):
            return np.interp(stamps, s.t_truth, x)

        position, velocity = truth(s.c_true), truth(s.v_true)
        if spec.inputs == 2:
            lateral = (truth(s.l_true), truth(s.vl_true))
    return pairs_from_series(stamps, position, velocity, s.in_contact[keep], command, spec,
                             *lateral)


def dataset_from_bag(bag: str | Path, spec: DatasetSpec, horizon: int) -> Dataset:
    """The dataset of a collection bag: :func:`dataset_from_run` on its series."""
    return dataset_from_run(series_from_bag(bag), spec, horizon, _bag_source(bag))


def _bag_source(bag: str | Path) -> str:
    """A bag's run, as its description tells it (no machine path); the bag's folder name for
    a bag recorded without one."""
    try:
        desc = read_description(bag)
    except DescriptionError:
        return f"a bag named {Path(bag).name}"
    return run_source(f"graph ({desc.layout})", desc.experiment().name, desc.seed)


def dataset_from_run(series: BottleSeries, spec: DatasetSpec, horizon: int,
                     source: str) -> Dataset:
    """The dataset of a collection run's series; refuses data that is not persistently exciting
    of order ``horizon + 2 n`` (Definition 1, what the controller needs). With ``spec.order``
    0 the order is estimated (:func:`~tactile_servo.core.bottle.system_order.estimate_order`,
    the noise level ``eps_bar / 3`` per output, at least one state per output)."""
    u, y, stamps = pairs_from_run(series, spec, source)
    # the measurements' noise bound, also for outputs from the truth (online they are measured)
    eps_bar = estimate_noise_bound(y if spec.outputs_from == "features" else
                                   pairs_from_run(series, replace(spec, outputs_from="features"),
                                                  source)[1])
    order, how = spec.order, "set"
    if order == 0:
        try:
            est = estimate_order(u, y, noise_std=eps_bar / 3.0, min_order=y.shape[1])
        except ValueError as exc:  # too few samples to see an order in
            raise DatasetError(f"{source}: no system order from these data ({exc}): a longer "
                               f"window, or dataset.order set") from None
        order = est.order
        how = ("from the Hankel singular values "
               + " ".join(f"{v:.3g}" for v in est.singular_values[:8])
               + " (noise floor " + " ".join(f"{v:.3g}" for v in est.floor[:8]) + ")")
    rank, needed = persistency_rank(u, horizon + 2 * order)
    if rank < needed:
        raise DatasetError(f"{source}: inputs not persistently exciting of order "
                           f"{horizon + 2 * order}: Hankel rank {rank}, needed {needed}")
    rate = round(1.0 / float(np.median(np.diff(stamps))), 2)  # stamps are whole ns
    refs = f"c_ref {spec.reference_m} m" + (f", l_ref {spec.reference_lateral_m} m"
                                             if spec.inputs == 2 else "")
    if spec.used_samples:  # judged on what the controller will use: the newest samples
        judged = slice(-min(spec.used_samples, len(u)), None)
    else:
        judged = slice(None)
    quality = dataset_quality(u[judged], y[judged], order, horizon).as_dict()
    quality["samples_judged"] = len(u[judged])
    truth = ", outputs from the ground truth (a diagnostic)" if spec.outputs_from == "truth" \
        else ""
    return Dataset(u, y, rate, order, eps_bar,
                   f"{source} t = {stamps[0]:.3f}..{stamps[-1]:.3f} s, "
                   f"every {spec.sample_every} feature samples, {refs}, "
                   f"order {order} {how}{truth}", quality)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="the run's bag folder (or .mcap file)")
    parser.add_argument("--out", required=True, help="dataset file (.npz)")
    parser.add_argument("--sample-every", type=COUNT, default=2, help="feature samples per "
                        "control instant (the controller's sample_every)")
    parser.add_argument("--order", type=COUNT_OR_ZERO, default=0,
                        help="system order n (0: from the data's Hankel singular values)")
    parser.add_argument("--outputs", type=COUNT, default=2, choices=(1, 2, 4),
                        help="p: 2 = (c, c_dot); 4 = (c, c_dot, l, l_dot) with --inputs 2")
    parser.add_argument("--inputs", type=COUNT, default=1, choices=(1, 2),
                        help="m: 1 = the tilt, 2 = pitch and roll (the ball)")
    parser.add_argument("--reference", type=METRES, default=0.13, help="c_ref [m]")
    parser.add_argument("--reference-lateral", type=FINITE, default=0.0,
                        help="l_ref [m] (two inputs)")
    parser.add_argument("--start", type=SECONDS_OR_ZERO, default=0.0,
                        help="window start, sim time [s]")
    parser.add_argument("--end", type=SECONDS, default=float("inf"), help="window end [s]")
    parser.add_argument("--horizon", type=COUNT, default=50, help="L, for the excitation check")
    parser.add_argument("--used-samples", type=COUNT, default=200,
                        help="N the controller uses (the newest): the quality is judged on "
                             "them (0: on the whole window)")


def main(args: argparse.Namespace) -> int:
    if (args.inputs == 2) != (args.outputs == 4):
        print("error: --outputs 4 goes with --inputs 2", file=sys.stderr)
        return 2
    spec = DatasetSpec(args.sample_every, args.order, args.outputs, args.reference,
                       args.start, args.end, args.inputs, args.reference_lateral,
                       args.used_samples)
    try:
        data = dataset_from_bag(args.bag, spec, args.horizon)
    except DatasetError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    data.save(args.out)
    print(f"wrote {args.out}: {len(data.u)} samples at {data.rate_hz} Hz, n = {data.order}, "
          f"eps_bar = {data.eps_bar.tolist()}; {data.source}")
    print(quality_summary(data.quality))
    return 0


def quality_summary(quality: dict) -> str:
    """A dataset's quality in one line (what its collection is judged by)."""
    if not quality:
        return "quality: not recorded (a dataset made before it was)"
    return (f"quality ({quality['samples_judged']} samples): the collector's law explains "
            f"{100 * quality['collector_share']:.0f} % of the input increments' variance; "
            f"input Hankel "
            f"rank {quality['input_hankel_rank']} of {quality['input_hankel_rank_needed']} "
            f"(depth {quality['input_hankel_depth']}), inverse condition "
            f"{quality['input_hankel_inverse_condition']:.3g}; joint data "
            f"{quality['data_hankel_inverse_condition']:.3g}")
