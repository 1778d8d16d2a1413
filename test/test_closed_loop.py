"""The closed loop as a ROS graph (every node its own process), lockstep: tactile-servo experiment."""
import json

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from tactile_servo.experiment import run_experiment

EXPECTED_TOPICS = {"/skin/frame", "/skin/layout", "/joint_states", "/sim/contact_truth", "/clock",
                   "/tactile/features", "/tactile/contact_info", "/controller/forearm_tilt",
                   "/joint_commands"}
METRIC_KEYS = {"controller", "seed", "duration_s", "bottle_fell", "time_on_skin_s",
               "rms_position_error_m", "max_abs_position_error_m", "command_total_variation_rad",
               "command_rms_rate_rad_s", "realtime_factor", "settling_time_s"}


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pid_keeps_the_bottle_on_for_20_s_with_noise_and_three_pushes(tmp_path, seed):
    metrics = run_experiment("config/experiments/bottle_pid.yaml", tmp_path, seed=seed,
                             progress=False)
    assert METRIC_KEYS <= set(metrics)
    assert metrics["duration_s"] == 20.0 and len(metrics["settling_time_s"]) == 3
    assert not metrics["bottle_fell"], metrics
    assert metrics["time_on_skin_s"] == 20.0
    assert json.loads((tmp_path / "metrics.json").read_text())["seed"] == seed
    assert (tmp_path / "run.png").stat().st_size > 10_000
    # every topic of the graph is in the bag, 300 Hz topics complete (lockstep loses nothing)
    with Reader(tmp_path / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert EXPECTED_TOPICS <= set(counts)
    for topic in EXPECTED_TOPICS - {"/skin/layout"}:
        assert counts[topic] == 6000, (topic, counts[topic])
    assert counts["/skin/layout"] == 1
    assert "0 command timeouts" in (tmp_path / "logs" / "bottle_sim.log").read_text()


def test_ddmpc_keeps_the_bottle_on_for_20_s_with_noise_and_three_pushes(tmp_path):
    metrics = run_experiment("config/experiments/bottle_ddmpc.yaml", tmp_path, seed=1,
                             progress=False)
    assert METRIC_KEYS <= set(metrics)
    assert not metrics["bottle_fell"], metrics
    assert metrics["time_on_skin_s"] == 20.0
    counts = metrics["message_counts"]
    assert counts["/controller/forearm_tilt"] == 6000  # a command for every frame (held)
    # 150 Hz control: 3000 instants, the first n - 1 = 3 only fill the history
    assert counts["/controller/ddmpc_status"] == 2997, counts
    assert counts["/controller/predicted_contact"] + sum(
        metrics["ddmpc"]["fallbacks"].values()) == 2997
    stats = metrics["ddmpc"]
    # lockstep: the time budget is reported, not enforced, so every step is a solved QP
    assert stats["fallbacks"] == {}, stats
    assert stats["max_slack_ratio"] < 1.0, stats  # bound (10) holds at every solve
    # the bag cut as data: every instant in the controller's phase, its input the command the
    # controller set at the instant before (its status carries that command)
    from tactile_servo.analysis import load_ddmpc_status
    from tactile_servo.dataset import DatasetSpec, pairs_from_bag

    u, y, stamps = pairs_from_bag(tmp_path / "bag", DatasetSpec(sample_every=2))
    alpha_at = {round(r["t"], 9): float(r["alpha_rad"]) for r in load_ddmpc_status(tmp_path / "bag")}
    pairs = [(u[i, 0], alpha_at[round(stamps[i - 1], 9)]) for i in range(1, len(stamps))
             if round(stamps[i - 1], 9) in alpha_at]
    assert len(stamps) == 2999 and len(pairs) >= 2990
    got, expected = np.array(pairs).T
    assert np.allclose(got, expected, rtol=1e-8, atol=1e-12)
