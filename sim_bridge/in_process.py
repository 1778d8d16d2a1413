"""An experiment file run in one process, frame by frame, without ROS: the graph's own objects.

``tactile-servo experiment FILE --driver in-process`` and ``tactile-servo tune pid`` use it. It
builds, from the same experiment file and overrides as the graph runner
(:func:`tactile_servo.experiment.run_overrides`), the same core objects the nodes wrap
(:mod:`tactile_servo.pipeline`), and passes between them what the messages would carry, with
the same rounding (stamps to nanoseconds, tactel forces and the layout table to float32):

    world.step_frame -> FeaturePipeline.update -> FeatureGate.admit -> TiltServo.update
                     -> ForearmCommander.command -> merge_joint_command -> world

The command answering a frame takes effect before the next frame, the lockstep graph's
causality. The run is scored by the scenario's analysis on the same kind of series a bag gives,
so its metrics equal the graph's (``test_in_process_equals_graph``).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from sim_bridge.skin_sim import SimulationConfig, SkinSimulation
from tactile_servo.analysis import analyse_series
from tactile_servo.analysis.bottle import SeriesRecorder
from tactile_servo.core.commands import JointLimits, merge_joint_command
from tactile_servo.core.ddmpc_servo import DdmpcServo
from tactile_servo.core.errors import InputError
from tactile_servo.core.ik import ForearmCommander
from tactile_servo.core.servo import update_servo
from tactile_servo.core.skin_layout import pack_layout_points, unpack_layout_points
from tactile_servo.core.stamps import wire_stamp
from tactile_servo.experiment_file import Experiment, load_experiment
from tactile_servo.paths import resolve_config_path
from tactile_servo.pipeline import (TILT_CONTROLLERS, ForearmIkParams, TactileFeaturesParams,
                                    calibration_from_points, ddmpc_status_values,
                                    feature_gate, feature_pipeline)

__all__ = ["run_in_process", "run_bottle_loop", "run_pad_loop"]

FEATURES, IK = "tactile_features", "forearm_ik"


def _controller_node(exp: Experiment) -> str:
    found = [n for n in exp.nodes if n in TILT_CONTROLLERS]
    if len(found) != 1:
        raise ValueError(f"{exp.path}: in process needs exactly one tilt controller among "
                         f"{exp.nodes} (one of {sorted(TILT_CONTROLLERS)})")
    return found[0]


def run_bottle_loop(exp: Experiment, overrides: dict[str, dict], duration_s: float,
                    progress: bool = False):
    """The bottle graph in one process; returns (series, wall time [s])."""
    sim_cfg = exp.config(exp.run.simulator, SimulationConfig, "sim.", sets=overrides)
    features_params = exp.config(FEATURES, TactileFeaturesParams, sets=overrides)
    controller = _controller_node(exp)
    params_type, build = TILT_CONTROLLERS[controller]
    controller_params = exp.config(controller, params_type, sets=overrides)
    servo = build(controller_params)
    commander = ForearmCommander(exp.config(IK, ForearmIkParams, sets=overrides))
    world = SkinSimulation(sim_cfg)
    try:
        cal = world.calibration
        rows, cols = cal.layout.cell_index
        # what the latched skin/layout message carries (float32 table), as the node reads it
        points = unpack_layout_points(pack_layout_points(
            cal.positions_m, rows, cols, world.skin.sample_offsets_s, cal.dead))
        calibration, offsets = calibration_from_points(cal.layout, points)
        features = feature_pipeline(features_params, calibration, offsets)
        gate = feature_gate(controller_params)
        limits = JointLimits(tuple(world.joint_names), world.joint_lower, world.joint_upper)
        command = np.array(sim_cfg.world.arm.initial_positions_rad, dtype=float)
        rec = SeriesRecorder()
        start = time.perf_counter()
        for _ in _frames(duration_s, world.frame_period_s, progress):
            r = world.step_frame()
            now = wire_stamp(world.time_s)
            rec.truth.append((now, r.truth.position_m, r.truth.velocity_m_s, r.truth.gap_m))
            rec.fault_events.extend((e.time_s, e.kind, e.edge) for e in r.events)
            if not r.delivered:
                continue  # a skin pause (fault): no frame, so nothing downstream runs
            image = cal.layout.to_image(r.frame.forces_n).astype(np.float32)
            try:
                f = features.update(wire_stamp(r.frame.stamp_s), image)
            except InputError:
                continue  # the node publishes nothing for a rejected frame
            stamp = wire_stamp(f.stamp_s)
            rec.features.append((stamp, f.position_m, f.velocity_m_s, f.in_contact))
            alpha = servo.alpha
            try:
                sample = gate.admit(stamp, f.in_contact, f.position_m, f.velocity_m_s)
                out = update_servo(servo, sample)
                alpha = out.alpha
                if out.step is not None and isinstance(servo, DdmpcServo):
                    values = ddmpc_status_values(out.step, out.alpha, servo.swaps)
                    values["t"] = stamp
                    rec.ddmpc_status.append(values)
            except InputError:
                pass  # the node repeats its last command
            rec.tilt.append((stamp, alpha))
            try:
                commander.command(alpha, stamp)
            except InputError:
                pass  # the IK node repeats its last valid command
            rec.command.append((stamp, commander.q.tolist()))
            try:
                command = merge_joint_command(world.joint_names, commander.q, limits, command)
                world.set_joint_command(command, stamp)
            except InputError:
                pass  # the simulator holds its last valid command
        return rec.series(), time.perf_counter() - start
    finally:
        world.close()


def _frames(duration_s: float, period_s: float, progress: bool):
    """The frame indices of a run of ``duration_s``, with a progress bar if asked."""
    frames = int(round(duration_s / period_s))
    if not progress:
        yield from range(frames)
        return
    from tqdm import tqdm

    with tqdm(total=frames, unit="frame", desc="in process", leave=False) as bar:
        for k in range(frames):
            yield k
            bar.update(1)


def run_pad_loop(exp: Experiment, overrides: dict[str, dict], duration_s: float,
                 progress: bool = False):
    """The pad graph of paper 001 in one process; returns (series, wall time [s]).

        world.step_frame -> JacobianServo.update (or TeachMotion.velocity)
                         -> PadCommander.command -> merge_joint_command -> world

    The IK anchors on the first frame's measured joints (the node: its first joint state)."""
    from sim_bridge.pad_sim import PadSimulation, PadSimulationConfig
    from tactile_servo.analysis.pad import PadSeriesRecorder
    from tactile_servo.core.pad_ik import PadCommander
    from tactile_servo.core.teach_motion import TeachMotion
    from tactile_servo.pipeline import (JacobianServoParams, PadIkParams, PadTeacherParams,
                                        jacobian_servo, jacobian_status_values)

    sim_cfg = exp.config(exp.run.simulator, PadSimulationConfig, "sim.", sets=overrides)
    if "jacobian_servo" in exp.nodes:
        servo = jacobian_servo(exp.config("jacobian_servo", JacobianServoParams, sets=overrides))
        teacher = None
    elif "pad_teacher" in exp.nodes:
        servo = None
        teacher = TeachMotion(exp.config("pad_teacher", PadTeacherParams, sets=overrides).motion)
    else:
        raise ValueError(f"{exp.path}: in process needs jacobian_servo or pad_teacher among "
                         f"{exp.nodes}")
    commander = PadCommander(exp.config("pad_ik", PadIkParams, sets=overrides))
    world = PadSimulation(sim_cfg)
    try:
        limits = JointLimits(tuple(world.joint_names), world.joint_lower, world.joint_upper)
        command = np.array(sim_cfg.world.initial_pose, dtype=float)
        rec = PadSeriesRecorder()
        start = time.perf_counter()
        for _ in _frames(duration_s, world.frame_period_s, progress):
            frame = world.step_frame()
            stamp = wire_stamp(frame.stamp_s)
            rec.joints.append((stamp, frame.joint_positions.tolist()))
            rec.contact.append((stamp, frame.contact_force_n))
            rec.images.append((stamp, frame.image_kpa))
            if not commander.started:
                commander.start(frame.joint_positions)
            if servo is not None:
                out = servo.update(stamp, frame.image_kpa)
                values = jacobian_status_values(out, servo.sequencer.demo.steps)
                values["t"] = stamp
                rec.status.append(values)
                velocity = out.velocity
            else:
                velocity = teacher.velocity(stamp)
            rec.twist.append((stamp, [float(v) for v in velocity]))
            try:
                q = commander.command(velocity, stamp)
                command = merge_joint_command(world.joint_names, q, limits, command)
                world.set_joint_command(command)
            except InputError:
                pass  # the IK / the simulator keep their last valid command
        return rec.series(), time.perf_counter() - start
    finally:
        world.close()


# simulator node -> its in-process loop
LOOPS = {"bottle_sim": run_bottle_loop, "pad_sim": run_pad_loop}


def run_in_process(path: str | Path, out: str | Path | None = None, seed: int | None = None,
                   duration_s: float | None = None, sets: list[str] = (),
                   progress: bool = False, overwrite: bool = False) -> dict:
    """Run an experiment file in process; its metrics (and, with ``out``, ``metrics.json``,
    plots and a collection run's dataset inputs) like the graph runner's."""
    from tactile_servo.experiment import collected_data_sets, finish_run, run_overrides

    path = resolve_config_path(path)
    exp = load_experiment(path)
    run = exp.run
    seed = run.seed if seed is None else int(seed)
    duration = run.duration_s if duration_s is None else float(duration_s)
    out_dir = None if out is None else Path(out)
    runner = (lambda p, o, **kw: run_in_process(p, o, **kw))
    sets = list(sets) + collected_data_sets(exp, out_dir or Path("."), list(sets), progress,
                                            overwrite, runner=runner)
    if run.process_faults:
        raise ValueError(f"{path}: experiment.process_faults kill node processes; in process "
                         f"there are none (--driver graph)")
    if run.simulator not in LOOPS:
        raise ValueError(f"{path}: no in-process loop for simulator '{run.simulator}' "
                         f"(have {sorted(LOOPS)})")
    overrides = run_overrides(exp, seed=seed, duration_s=duration, realtime=False, sets=sets,
                              bag=None)
    series, wall = LOOPS[run.simulator](exp, overrides, duration, progress)
    metrics = analyse_series(series, exp, out_dir, seed=seed, duration_s=duration,
                             wall_time_s=wall, overrides=overrides)
    metrics["layout"] = "in-process"
    if out_dir is not None:
        finish_run(exp, metrics, series, f"in-process run of {exp.name} seed {seed}", out_dir,
                   overrides)
    return metrics
