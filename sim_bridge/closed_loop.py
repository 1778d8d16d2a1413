"""The closed loop in one process, frame by frame: the same core code the ROS graph runs.

``skin frame -> ContactExtractor + VelocityEstimator -> controller -> ForearmIk -> joint command``,
the command taking effect for the next frame: exactly the lockstep graph's causality (the sim
waits for the command answering each frame). Used for gain searches and quick checks, where
starting processes would dominate; the experiment runner runs the real graph.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from sim_bridge.skin_sim import SimulationConfig, SkinSimulation
from tactile_servo.core.features import (ContactExtractor, ContactFeatures, FeatureConfig,
                                         VelocityEstimator, VelocityFilterConfig)
from tactile_servo.core.ik import ForearmIk, IkConfig, IkError
from tactile_servo.core.pid import IncrementalPid, PidConfig
from tactile_servo.core.robot import ARM_JOINT_NAMES, arm_urdf_path

__all__ = ["LoopTrace", "run_pid_loop", "run_loop"]


@dataclass
class LoopTrace:
    """Per-frame record of a closed-loop run (truth is for evaluation only)."""

    t: list[float] = field(default_factory=list)
    c_true: list[float] = field(default_factory=list)
    gap: list[float] = field(default_factory=list)
    c_meas: list[float] = field(default_factory=list)
    v_meas: list[float] = field(default_factory=list)
    v_true: list[float] = field(default_factory=list)
    alpha: list[float] = field(default_factory=list)
    q_cmd: list[np.ndarray] = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in vars(self).items()}


Controller = Callable[[ContactFeatures, float, float], float]  # (features, c_dot, dt) -> alpha


def run_loop(sim_config: SimulationConfig, controller: Controller, duration_s: float,
             features: FeatureConfig | None = None, velocity: VelocityFilterConfig | None = None,
             ik_config: IkConfig | None = None, stop_when_fallen: bool = True) -> LoopTrace:
    sim = SkinSimulation(sim_config)
    try:
        layout = sim.calibration.layout
        extractor = ContactExtractor(sim.calibration, features or FeatureConfig(),
                                     sim.skin.sample_offsets_s)
        estimator = VelocityEstimator(velocity or VelocityFilterConfig())
        q_cmd = np.array(sim_config.world.arm.initial_positions_rad, dtype=float)
        ik = ForearmIk(arm_urdf_path(), ik_config or IkConfig(), ARM_JOINT_NAMES, q_cmd)
        trace = LoopTrace()
        last_stamp = None
        alpha = 0.0
        length = sim.world.foam_bounds_m[1]
        frames = int(round(duration_s / sim.frame_period_s))
        for _ in range(frames):
            r = sim.step_frame()
            f = extractor.extract(r.frame.stamp_s, layout.to_image(r.frame.forces_n))
            if f.in_contact:
                c_dot = estimator.update(f.stamp_s, f.position_m)
            else:
                estimator.reset()
                c_dot = 0.0
            # dt between feature stamps, as the controller node computes it from its messages
            dt = sim.frame_period_s if last_stamp is None else f.stamp_s - last_stamp
            last_stamp = f.stamp_s
            alpha = controller(f, c_dot, dt)
            try:
                q_cmd = ik.solve(alpha, q_cmd, sim.frame_period_s)
            except IkError:
                pass  # hold the last command, as the IK node does
            sim.world.set_joint_command(q_cmd)
            trace.t.append(r.truth.stamp_s)
            trace.c_true.append(r.truth.position_m)
            trace.v_true.append(r.truth.velocity_m_s)
            trace.gap.append(r.truth.gap_m)
            trace.c_meas.append(f.position_m)
            trace.v_meas.append(c_dot)
            trace.alpha.append(alpha)
            trace.q_cmd.append(q_cmd.copy())
            if stop_when_fallen and (abs(r.truth.gap_m) > 0.01
                                     or not 0.0 <= r.truth.position_m <= length):
                break
        return trace
    finally:
        sim.close()


def run_pid_loop(sim_config: SimulationConfig, pid_config: PidConfig, duration_s: float,
                 **kwargs) -> LoopTrace:
    pid = IncrementalPid(pid_config)
    return run_loop(sim_config, lambda f, v, dt: pid.step(f.in_contact, f.position_m, v, dt),
                    duration_s, **kwargs)


def run_ddmpc_loop(sim_config: SimulationConfig, dataset, servo_config, duration_s: float,
                   steps: list | None = None, **kwargs) -> LoopTrace:
    """The DDMPC servo in the loop; ``steps`` (if given) collects every control instant's
    :class:`tactile_servo.core.ddmpc.DdmpcStep`."""
    from tactile_servo.core.ddmpc_servo import DdmpcServo

    servo = DdmpcServo(dataset, servo_config)

    def control(f, v, dt):
        out = servo.update(f.in_contact, f.position_m, v)
        if steps is not None and out.step is not None:
            steps.append(out.step)
        return out.alpha

    return run_loop(sim_config, control, duration_s, **kwargs)
