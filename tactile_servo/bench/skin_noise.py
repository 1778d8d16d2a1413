"""How noisy the skin's tactile velocity is on a rolling bottle (paper 000, section II-C, Fig. 4).

The bottle is rolled to and fro by a controller that reads the simulator's ground truth, not the
skin: ``alpha = kp (c - c_ref(t)) + kd c_dot`` with ``c_ref(t) = c_0 + A sin(2 pi f t)``, so the
motion is the same whatever the skin reports. The skin's frames go through the feature pipeline
of the ``tactile_features`` node; :func:`tactile_servo.analysis.velocity_noise.velocity_noise` then
compares the measured velocity with the true one (raw first differences, and both through the
features' FIR). ``tactile-servo bench skin-noise`` prints the figures for each read-out effect
alone and for the default skin; a test pins the default to the paper's statement.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
from dataclasses import dataclass
from pathlib import Path

from sim_bridge.bottle.simulation import BottleSimulationConfig
from tactile_servo.analysis.bottle import BottleSeries
from tactile_servo.analysis.bottle_plots import plot_velocity_noise
from tactile_servo.analysis.velocity_noise import VelocityNoise, velocity_noise
from tactile_servo.core.bottle.pid import IncrementalPid, PidConfig
from tactile_servo.core.stamps import wire_stamp
from tactile_servo.paths import resolve_config_path
from tactile_servo.run.in_process import BottleChain
from tactile_servo.spec.bottle_nodes import ForearmIkParams, TactileFeaturesParams
from tactile_servo.spec.experiment import load_experiment, parse_sets

__all__ = ["RollingMotion", "EFFECTS", "effects_off_sets", "rolling_series",
           "rolling_velocity_noise", "effect_table", "configs", "add_arguments", "main"]


@dataclass(frozen=True)
class RollingMotion:
    """The ground-truth controller's reference and gains."""

    centre_m: float = 0.13
    amplitude_m: float = 0.01
    frequency_hz: float = 0.5
    kp_rad_per_m: float = 4.0  # an incremental PID (the baseline's law) on the true c, c_dot
    kd_rad_s_per_m: float = 0.6
    start_s: float = 0.5  # the bottle settles on the skin first, forearm level
    ramp_s: float = 1.0  # then the reference's amplitude ramps up
    duration_s: float = 8.0

    def reference(self, t_s: float) -> float:
        """c_ref(t) [m]: the centre, then the sine with its amplitude ramped up."""
        if t_s < self.start_s:
            return self.centre_m
        a = self.amplitude_m * min((t_s - self.start_s) / self.ramp_s, 1.0)
        return self.centre_m + a * math.sin(2.0 * math.pi * self.frequency_hz
                                            * (t_s - self.start_s))


def rolling_series(sim: BottleSimulationConfig, features: TactileFeaturesParams,
                   ik: ForearmIkParams, motion: RollingMotion = RollingMotion()) -> BottleSeries:
    """The run's series (truth, features, tilt) with the bottle rolled by ``motion``: the
    in-process driver's chain, its tilt from the ground-truth law instead of a controller (at
    the frame's end, acting at once: no command delay, the motion is not what is measured)."""
    chain = BottleChain(sim, features, ik)
    pid = IncrementalPid(PidConfig(kp=motion.kp_rad_per_m, kd=motion.kd_rad_s_per_m))
    period = chain.world.frame_period_s
    try:
        for _ in range(int(round(motion.duration_s / period))):
            r, f = chain.sense()
            if f is None:
                continue
            now = wire_stamp(chain.world.time_s)
            pid.config.reference_m = motion.reference(now)
            alpha = pid.step(r.truth.gap_m < 0.001, r.truth.position_m, r.truth.velocity_m_s,
                             period)
            chain.act(alpha, now, delayed=False)
        return chain.recorder.series()
    finally:
        chain.close()


def rolling_velocity_noise(sim: BottleSimulationConfig, features: TactileFeaturesParams,
                           ik: ForearmIkParams, motion: RollingMotion = RollingMotion()
                           ) -> VelocityNoise:
    """:class:`VelocityNoise` of the skin ``sim`` on the rolling motion, with the features'
    FIR (order, cut-off, nominal rate) as configured in ``features``."""
    s = rolling_series(sim, features, ik, motion)
    v = features.velocity
    return velocity_noise(s, v.fir_order, v.fir_cutoff_hz, v.nominal_rate_hz)


# each read-out effect of the skin (sim_bridge.bottle.skin.ReadoutConfig) and the parameters that
# switch it on (off: all at 0)
EFFECTS: dict[str, tuple[str, ...]] = {
    "creep and hysteresis": ("creep_fraction",),
    "row common mode": ("row_gain_noise", "row_noise_counts"),
    "column noise": ("column_noise_counts",),
    "ghosting": ("ghosting",),
    "scan crosstalk": ("scan_crosstalk",),
    "controller gain and offset": ("controller_gain_std", "controller_gain_drift",
                                   "controller_offset_counts"),
}


def effects_off_sets(node: str = "bottle_sim") -> list[str]:
    """``--set`` overrides that switch every read-out effect off: white per-tactel noise, drift
    and gain mismatch only."""
    return [f"{node}.sim.skin.readout.{n}=0.0" for names in EFFECTS.values() for n in names]


def effect_table(sim: BottleSimulationConfig, features: TactileFeaturesParams, ik: ForearmIkParams,
                 motion: RollingMotion = RollingMotion()) -> list[dict]:
    """Velocity noise with none of the effects, each alone (at ``sim``'s values), and all."""
    every = [n for names in EFFECTS.values() for n in names]
    rows = []
    configs = [("none (white noise, drift, gain mismatch)", every)]
    configs += [(f"{effect} alone", [n for n in every if n not in names])
                for effect, names in EFFECTS.items()]
    configs.append(("all (the defaults)", []))
    for label, off in configs:
        cfg = copy.deepcopy(sim)
        for name in off:
            setattr(cfg.skin.readout, name, 0.0)
        vn = rolling_velocity_noise(cfg, features, ik, motion)
        rows.append({"skin": label, "true_rms_mm_s": 1e3 * vn.true_rms_m_s,
                     "raw_ratio": vn.raw_ratio, "fir_ratio": vn.fir_ratio,
                     "samples": vn.samples})
    return rows


def configs(sets: list[str] = ()) -> tuple[BottleSimulationConfig, TactileFeaturesParams,
                                             ForearmIkParams]:
    """The skin, features and IK of ``bottle_pid.yaml`` without its pushes, with ``sets``."""
    exp = load_experiment(resolve_config_path("experiments/bottle_pid.yaml"))
    overrides = parse_sets(["bottle_sim.sim.world.disturbance.times_s=[]",
                            "bottle_sim.sim.world.disturbance.impulses_n_s=[]", *sets], exp)
    return (exp.config("bottle_sim", BottleSimulationConfig, "sim.", sets=overrides),
            exp.config("tactile_features", TactileFeaturesParams, sets=overrides),
            exp.config("forearm_ik", ForearmIkParams, sets=overrides))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="override a parameter of bottle_pid.yaml's nodes (repeatable)")
    parser.add_argument("--json", help="write the rows to this JSON file")
    parser.add_argument("--plot", help="write a Fig. 4-like plot of the default skin (PNG)")


def main(args: argparse.Namespace) -> int:
    """``tactile-servo bench skin-noise``: the table of :func:`effect_table` and a Fig. 4-like
    plot of the default skin."""
    sim, features, ik = configs(args.set)
    rows = effect_table(sim, features, ik)
    print(f"{'skin':<36} {'true RMS mm/s':>13} {'raw err / RMS':>13} {'FIR noise / RMS':>15}")
    for r in rows:
        print(f"{r['skin']:<36} {r['true_rms_mm_s']:>13.1f} {r['raw_ratio']:>13.2f} "
              f"{r['fir_ratio']:>15.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    if args.plot:
        plot_velocity_noise(rolling_velocity_noise(sim, features, ik), Path(args.plot))
        print(f"wrote {args.plot}")
    return 0
