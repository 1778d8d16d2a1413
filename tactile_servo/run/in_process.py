"""The in-process driver: an experiment file run frame by frame in one process, without ROS, with
the graph's own objects.

From the same experiment file and overrides as the graph driver
(:func:`tactile_servo.run.lifecycle.run_overrides`) it builds the same core objects the nodes
wrap (:mod:`tactile_servo.spec.bottle_nodes`, :mod:`tactile_servo.spec.pad_nodes`) and calls the
same rules the nodes call, passing between them what the messages would carry, with the same
rounding (stamps to nanoseconds, tactel forces and the layout table to float32)::

    world.step_frame -> FeaturePipeline.answer -> TiltController.answer
                     -> ForearmCommander.answer -> JointCommandInput.accept -> world

The command answering a frame takes effect before the next frame, the lockstep graph's
causality. The run is scored by the scenario's analysis on the same kind of series a bag gives,
so its metrics equal the graph's.
"""
from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Iterator

import numpy as np
from tqdm import tqdm

from sim_bridge.ball.simulation import BallSimulation, BallSimulationConfig
from sim_bridge.bottle.simulation import BottleFrame, BottleSimulation, BottleSimulationConfig
from sim_bridge.pad.simulation import PadSimulation, PadSimulationConfig
from tactile_servo.analysis.bottle import SeriesRecorder
from tactile_servo.analysis.pad import PadSeriesRecorder
from tactile_servo.analysis.products import finish_run
from tactile_servo.analysis.provenance import run_source
from tactile_servo.analysis.scoring import analyse_series, analysis_of
from tactile_servo.core.bottle.features import TactileFeatures
from tactile_servo.core.bottle.forearm_ik import ForearmCommander
from tactile_servo.core.bottle.servo import TiltController
from tactile_servo.core.commands import JointCommandInput, JointLimits
from tactile_servo.core.pad.pad_ik import PadCommander
from tactile_servo.core.pad.teach_motion import TeachMotion
from tactile_servo.core.skin_layout import pack_layout_points, unpack_layout_points
from tactile_servo.core.stamps import wire_stamp
from tactile_servo.run.lifecycle import Runner, RunPlan, collected_data_sets, run_overrides
from tactile_servo.spec.ball_nodes import BALL_TILT_CONTROLLERS
from tactile_servo.spec.bottle_nodes import (TILT_CONTROLLERS, ForearmIkParams,
                                             TactileFeaturesParams, calibration_from_points,
                                             feature_pipeline, tilt_controller)
from tactile_servo.spec.experiment import Experiment
from tactile_servo.spec.pad_nodes import (JacobianServoParams, PadIkParams, PadTeacherParams,
                                          jacobian_servo)

__all__ = ["run_in_process", "BottleChain", "run_bottle_loop", "run_pad_loop", "LOOPS"]

FEATURES, IK = "tactile_features", "forearm_ik"
# the forearm's worlds: simulator node -> (its simulation's configuration, the simulation)
FOREARM_WORLDS = {"bottle_sim": (BottleSimulationConfig, BottleSimulation),
                  "ball_sim": (BallSimulationConfig, BallSimulation)}
# every tilt controller of the forearm, one axis (the bottle) or two (the ball)
FOREARM_CONTROLLERS = {**TILT_CONTROLLERS, **BALL_TILT_CONTROLLERS}


class BottleChain:
    """The bottle graph's world, features and IK in one process, each input passed as its
    message would carry it: :meth:`sense` a frame, then :meth:`act` on a tilt command. What
    decides the tilt is the caller's (the experiment's controller; a study's own law).
    ``simulation`` is the world (the bottle's, or the ball's with a ``BallSimulationConfig``)."""

    def __init__(self, sim: BottleSimulationConfig | BallSimulationConfig,
                 features: TactileFeaturesParams, ik: ForearmIkParams,
                 simulation: type[BottleSimulation] = BottleSimulation):
        self.commander = ForearmCommander(ik)
        self.world = simulation(sim)
        cal = self.world.calibration
        rows, cols = cal.layout.cell_index
        # what the latched skin/layout message carries (float32 table), as the node reads it
        points = unpack_layout_points(pack_layout_points(
            cal.positions_m, rows, cols, self.world.skin.sample_offsets_s, cal.dead))
        self.features = feature_pipeline(features, *calibration_from_points(cal.layout, points))
        w = self.world
        self.joint_input = JointCommandInput(
            JointLimits(tuple(w.joint_names), w.joint_lower, w.joint_upper),
            np.array(sim.world.arm.initial_positions_rad, dtype=float))
        self.recorder = SeriesRecorder()

    def sense(self) -> tuple[BottleFrame, TactileFeatures | None]:
        """One frame of the world and its features, as ``tactile/features`` carries them (None:
        no frame went out, a skin pause, or the features node rejected it)."""
        world, rec = self.world, self.recorder
        r = world.step_frame()
        t = r.truth
        rec.truth.append((wire_stamp(world.time_s), t.position_m, t.velocity_m_s, t.gap_m,
                          t.lateral_m, t.lateral_velocity_m_s))
        rec.fault_events.extend((e.time_s, e.kind, e.edge) for e in r.events)
        if not r.delivered:
            return r, None  # a skin pause (fault): no frame, so nothing downstream runs
        image = world.calibration.layout.to_image(r.frame.forces_n).astype(np.float32)
        f = self.features.answer(wire_stamp(r.frame.stamp_s), image).features
        if f is None:
            return r, None
        f = replace(f, stamp_s=wire_stamp(f.stamp_s))
        rec.features.append((f.stamp_s, f.position_m, f.velocity_m_s, f.in_contact,
                             f.lateral_m, f.lateral_velocity_m_s))
        return r, f

    def act(self, alpha: float, stamp_s: float, delayed: bool = True,
            roll: float | None = None) -> None:
        """The tilt command ``alpha`` (and ``roll``, two axes) stamped ``stamp_s`` through the
        IK to the world (acting after the world's command delay unless not ``delayed``)."""
        self.recorder.tilt.append((stamp_s, alpha, np.nan if roll is None else roll))
        q = self.commander.answer(alpha, stamp_s, roll).positions
        self.recorder.command.append((stamp_s, q.tolist()))
        command = self.joint_input.accept(self.world.joint_names, q)
        if command.rejected is None:
            self.world.set_joint_command(command.positions, stamp_s if delayed else None)

    def close(self) -> None:
        self.world.close()


def _controller_node(exp: Experiment) -> str:
    found = [n for n in exp.nodes if n in FOREARM_CONTROLLERS]
    if len(found) != 1:
        raise ValueError(f"{exp.path}: in process needs exactly one tilt controller among "
                         f"{exp.nodes} (one of {sorted(FOREARM_CONTROLLERS)})")
    return found[0]


def frames(duration_s: float, period_s: float, progress: bool) -> Iterator[int]:
    """The frame indices of a run of ``duration_s``, with a progress bar if asked."""
    count = int(round(duration_s / period_s))
    with tqdm(total=count, unit="frame", desc="in process", leave=False,
              disable=not progress) as bar:
        for k in range(count):
            yield k
            bar.update(1)


def run_bottle_loop(exp: Experiment, overrides: dict[str, dict], duration_s: float,
                    progress: bool = False):
    """The bottle (or ball) graph in one process; returns (series, wall time [s])."""
    node = _controller_node(exp)
    params_type, build = FOREARM_CONTROLLERS[node]
    params = exp.config(node, params_type, sets=overrides)
    controller: TiltController = tilt_controller(params, build(params))
    config_type, simulation = FOREARM_WORLDS[exp.run.simulator]
    chain = BottleChain(exp.config(exp.run.simulator, config_type, "sim.", sets=overrides),
                        exp.config(FEATURES, TactileFeaturesParams, sets=overrides),
                        exp.config(IK, ForearmIkParams, sets=overrides), simulation)
    try:
        start = time.perf_counter()
        for _ in frames(duration_s, chain.world.frame_period_s, progress):
            _, f = chain.sense()
            if f is None:
                continue
            tilt = controller.answer(f)
            if tilt.status is not None:  # what the controller's status topic would carry
                chain.recorder.ddmpc_status.append({**tilt.status, "t": f.stamp_s})
            chain.act(tilt.alpha, f.stamp_s, roll=tilt.roll)
        return chain.recorder.series(), time.perf_counter() - start
    finally:
        chain.close()


def run_pad_loop(exp: Experiment, overrides: dict[str, dict], duration_s: float,
                 progress: bool = False):
    """The pad graph of paper 001 in one process; returns (series, wall time [s]).

        world.step_frame -> JacobianServo.update (or TeachMotion.velocity)
                         -> PadCommander.answer -> JointCommandInput.accept -> world

    The IK anchors on the first frame's measured joints (the node: its first joint state)."""
    sim_cfg = exp.config(exp.run.simulator, PadSimulationConfig, "sim.", sets=overrides)
    servo = teacher = None
    if "jacobian_servo" in exp.nodes:
        servo = jacobian_servo(exp.config("jacobian_servo", JacobianServoParams, sets=overrides))
    elif "pad_teacher" in exp.nodes:
        teacher = TeachMotion(exp.config("pad_teacher", PadTeacherParams, sets=overrides).motion)
    else:
        raise ValueError(f"{exp.path}: in process needs jacobian_servo or pad_teacher among "
                         f"{exp.nodes}")
    commander = PadCommander(exp.config("pad_ik", PadIkParams, sets=overrides))
    world = PadSimulation(sim_cfg)
    try:
        joint_input = JointCommandInput(
            JointLimits(tuple(world.joint_names), world.joint_lower, world.joint_upper),
            np.array(sim_cfg.world.initial_pose, dtype=float))
        rec = PadSeriesRecorder()
        start = time.perf_counter()
        for _ in frames(duration_s, world.frame_period_s, progress):
            frame = world.step_frame()
            stamp = wire_stamp(frame.stamp_s)
            rec.joints.append((stamp, frame.joint_positions.tolist()))
            rec.contact.append((stamp, frame.contact_force_n))
            rec.images.append((stamp, frame.image_kpa))
            if not commander.started:
                commander.start(frame.joint_positions)
            commander.track(frame.joint_positions)  # the node: this frame's joint state
            if servo is not None:
                out = servo.update(stamp, frame.image_kpa)
                rec.status.append({**out.status_values(servo.sequencer.demo.steps), "t": stamp})
                velocity = out.velocity
            else:
                velocity = teacher.velocity(stamp)
            rec.twist.append((stamp, [float(v) for v in velocity]))
            q = commander.answer(velocity, stamp).positions
            command = joint_input.accept(world.joint_names, q)
            if command.rejected is None:
                world.set_joint_command(command.positions)
        return rec.series(), time.perf_counter() - start
    finally:
        world.close()


# simulator node -> its in-process loop
LOOPS = {"bottle_sim": run_bottle_loop, "ball_sim": run_bottle_loop, "pad_sim": run_pad_loop}


def run_in_process(plan: RunPlan, out: str | Path | None, runner: Runner, sets: list[str] = (),
                   progress: bool = False, overwrite: bool = False,
                   figures: bool = True) -> dict:
    """Run an experiment in process; its metrics (and, with ``out``, ``metrics.json``, a
    collection run's dataset and, unless not ``figures``, the plots and the series they are
    drawn from) like the graph driver's. ``runner`` makes a collection run's data first."""
    exp, seed, duration = plan.experiment, plan.seed, plan.duration_s
    run = exp.run
    out_dir = None if out is None else Path(out)
    sets = list(sets) + collected_data_sets(exp, out_dir or Path("."), list(sets), runner,
                                            progress, overwrite)
    if run.process_faults:
        raise ValueError(f"{exp.path}: experiment.process_faults kill node processes; in "
                         f"process there are none (--driver graph)")
    if run.simulator not in LOOPS:
        raise ValueError(f"{exp.path}: no in-process loop for simulator '{run.simulator}' "
                         f"(have {sorted(LOOPS)})")
    overrides = run_overrides(exp, seed=seed, duration_s=duration, realtime=False, sets=sets,
                              bag=None)
    series, wall = LOOPS[run.simulator](exp, overrides, duration, progress)
    metrics = analyse_series(series, exp, out_dir if figures else None, seed=seed,
                             duration_s=duration, wall_time_s=wall, overrides=overrides)
    metrics["layout"] = "in-process"
    if out_dir is not None:
        save_series = analysis_of(exp).save_series
        if figures and save_series is not None:  # what figures drawn later need
            save_series(series, out_dir)
        finish_run(exp, metrics, series, run_source("in-process", exp.name, seed), out_dir,
                   overrides)
    return metrics
