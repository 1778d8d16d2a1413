"""The closed loop as a ROS graph (every node its own process), lockstep: tactile-servo experiment."""
import json
import struct
import sys

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from tactile_servo.run import run

EXPECTED_TOPICS = {"/skin/frame", "/skin/layout", "/joint_states", "/sim/contact_truth", "/clock",
                   "/tactile/features", "/tactile/contact_info", "/controller/forearm_tilt",
                   "/joint_commands"}
METRIC_KEYS = {"controller", "seed", "duration_s", "bottle_fell", "time_on_skin_s",
               "rms_position_error_m", "max_abs_position_error_m", "command_total_variation_rad",
               "command_rms_rate_rad_s", "realtime_factor", "settling_time_s"}


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pid_keeps_the_bottle_on_for_20_s_on_the_earlier_skin_with_three_pushes(tmp_path, seed):
    """The PID's graph on the skin without its read-out effects (white tactel noise, drift), where
    it balances tightly; on the shipped skin it balances with oscillation (docs/calibration.md)."""
    from tactile_servo.bench.skin_noise import effects_off_sets

    metrics = run("config/experiments/bottle_pid.yaml", tmp_path, seed=seed,
                  sets=effects_off_sets())
    assert METRIC_KEYS <= set(metrics)
    assert metrics["duration_s"] == 20.0 and len(metrics["settling_time_s"]) == 3
    assert not metrics["bottle_fell"], metrics
    assert metrics["time_on_skin_s"] == 20.0
    assert json.loads((tmp_path / "metrics.json").read_text())["seed"] == seed
    assert (tmp_path / "run.png").stat().st_size > 10_000
    # every topic of the graph is in the bag, 250 Hz topics complete (lockstep loses nothing)
    with Reader(tmp_path / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert EXPECTED_TOPICS <= set(counts)
    for topic in EXPECTED_TOPICS - {"/skin/layout"}:
        assert counts[topic] == 5000, (topic, counts[topic])
    assert counts["/skin/layout"] == 1
    assert "0 command timeouts" in (tmp_path / "logs" / "bottle_sim.log").read_text()


def test_ddmpc_keeps_the_bottle_on_for_20_s_on_the_noisy_skin_with_three_pushes(tmp_path):
    metrics = run("config/experiments/bottle_ddmpc.yaml", tmp_path, seed=1)
    assert METRIC_KEYS <= set(metrics)
    assert not metrics["bottle_fell"], metrics
    assert metrics["time_on_skin_s"] == 20.0
    counts = metrics["message_counts"]
    assert counts["/controller/forearm_tilt"] == 5000  # a command for every frame
    # 250 Hz control (every frame): 5000 instants, the first n - 1 = 3 only fill the history
    assert counts["/controller/ddmpc_status"] == 4997, counts
    # the prediction at every 10th solve (prediction_every), all of them solved
    assert counts["/controller/predicted_contact"] == counts["/controller/planned_tilt"] == 500
    stats = metrics["ddmpc"]
    # lockstep: the time budget is reported, not enforced, so every step is a solved QP
    assert stats["fallbacks"] == {}, stats
    assert stats["max_slack_ratio"] < 1.0, stats  # bound (10) holds at every solve
    # the bag cut as data: every instant in the controller's phase, its input the command the
    # controller set at the instant before (its status carries that command)
    from tactile_servo.analysis.bottle import series_from_bag
    from tactile_servo.analysis.ddmpc_dataset import DatasetSpec, pairs_from_bag

    u, y, stamps = pairs_from_bag(tmp_path / "bag", DatasetSpec(sample_every=1))
    alpha_at = {round(r["t"], 9): float(r["alpha_rad"])
                for r in series_from_bag(tmp_path / "bag").ddmpc_status}
    pairs = [(u[i, 0], alpha_at[round(stamps[i - 1], 9)]) for i in range(1, len(stamps))
             if round(stamps[i - 1], 9) in alpha_at]
    assert len(stamps) == 4999 and len(pairs) >= 4990
    got, expected = np.array(pairs).T
    assert np.allclose(got, expected, rtol=1e-8, atol=1e-12)


# wall-clock figures: never equal between two runs
WALL_CLOCK = {"realtime_factor", "message_counts", "layout"}
# the DDMPC's: solve times, and the count of solves over the time budget (a slow moment of the
# machine), which lockstep does not enforce
DDMPC_WALL_CLOCK = {"solve_time_ms", "max_slack_ratio", "over_time_budget"}


def _same(graph: dict, in_process: dict, rel: float, settle_s: float):
    """Every metric but the wall-clock ones agrees: floats within ``rel``, settling times within
    ``settle_s``, everything else exactly."""
    assert set(graph) - WALL_CLOCK == set(in_process) - WALL_CLOCK, \
        set(graph) ^ set(in_process)
    for key in set(graph) - WALL_CLOCK:
        g, p = graph[key], in_process[key]
        if key == "ddmpc":  # the rest is the controller's
            g = {k: v for k, v in g.items() if k not in DDMPC_WALL_CLOCK}
            p = {k: v for k, v in p.items() if k not in DDMPC_WALL_CLOCK}
            assert g == p, (g, p)
            assert graph[key]["max_slack_ratio"] == pytest.approx(
                in_process[key]["max_slack_ratio"], rel=rel, abs=0.0)
        elif key == "settling_time_s":
            assert len(g) == len(p) and all((a is None) == (b is None) for a, b in zip(g, p))
            assert [a for a in g if a is not None] == pytest.approx(
                [b for b in p if b is not None], abs=settle_s), (g, p)
        elif isinstance(g, float):  # NaN: no quiet window in a short run with a push, in both
            assert g == pytest.approx(p, rel=rel, abs=0.0, nan_ok=True), (key, g, p)
        else:
            assert g == p, (key, g, p)


# Both controllers' arithmetic is the same in every process: the metrics agree to the last
# digit. (Not so with proxsuite as the DDMPC's solver: its AVX2 build rounds differently from
# process to process, ~1e-15 rad in the first inputs, which the rolling bottle amplifies; the
# default solver, DAQP, reproduces bit for bit: test_daqp_runs_are_reproducible_...)
TOLERANCE = {"bottle_pid": (0.0, 0.0), "bottle_ddmpc": (0.0, 0.0)}


PUSH = ["bottle_sim.sim.world.disturbance.times_s=[1.0]",
        "bottle_sim.sim.world.disturbance.impulses_n_s=[0.03]"]


@pytest.fixture(scope="module")
def graph_run(tmp_path_factory):
    """``graph_run(name)``: (output folder, metrics) of a 3 s lockstep graph run of
    ``config/experiments/<name>.yaml`` with a push, seed 2; each made once for the module."""
    runs = {}

    def run_once(name: str):
        if name not in runs:
            out = tmp_path_factory.mktemp(name) / "graph"
            runs[name] = out, run(f"config/experiments/{name}.yaml", out, seed=2,
                                  duration_s=3.0, sets=PUSH)
        return runs[name]

    return run_once


@pytest.mark.parametrize("name", ["bottle_pid", "bottle_ddmpc"])
def test_in_process_equals_graph(tmp_path, graph_run, name):
    """One pipeline, two drivers: the in-process loop (no ROS) gives the graph's metrics, to
    the last digit, on a run with a push (so tuning and sweeps in process are trustworthy).
    The graph's bag is also read message by message by two independent readers."""
    out, graph = graph_run(name)
    in_process = run(f"config/experiments/{name}.yaml", tmp_path / "in_process",
                     driver="in-process", seed=2, duration_s=3.0, sets=PUSH)
    assert graph["layout"] == "processes" and in_process["layout"] == "in-process"
    assert not graph["bottle_fell"] and graph["max_abs_position_error_m"] > 0.005  # pushed
    _same(graph, in_process, *TOLERANCE[name])
    _bag_reads_with_rosbags_and_mcap_ros2(out / "bag")
    # the simulator's loop timing on /diagnostics: lockstep answers every frame in time
    from tactile_servo.bench.graph import sim_loop_status

    loop = sim_loop_status(out / "bag")
    assert loop["final"] == "true", loop  # the figures after the loop, recorded
    assert loop["frames"] == loop["answered_frames"] == "750", loop
    assert loop["missed_deadlines"] == "0" and loop["late_frames"] == "0", loop
    assert 0.0 < float(loop["answer_p50_ms"]) <= float(loop["answer_max_ms"]), loop


def test_single_process_layout_equals_in_process(tmp_path):
    """Every node in one graph_container process, one executor: the same PID run, to the last
    digit, and the bag as complete as with separate processes."""
    path = "config/experiments/bottle_pid.yaml"
    single = run(path, tmp_path / "single", seed=2, duration_s=3.0, sets=PUSH,
                 layout="single-process")
    in_process = run(path, None, driver="in-process", seed=2, duration_s=3.0, sets=PUSH)
    assert single["layout"] == "single-process"
    _same(single, in_process, *TOLERANCE["bottle_pid"])
    counts = single["message_counts"]
    for topic in EXPECTED_TOPICS - {"/skin/layout"}:
        assert counts[topic] == 750, (topic, counts)
    log = (tmp_path / "single" / "logs" / "graph_container.log").read_text()
    assert "0 command timeouts" in log


def _bag_reads_with_rosbags_and_mcap_ros2(bag):
    """Every message of a recorder-made bag, iterated by ``rosbags`` (AnyReader, deserialised)
    and by the ``mcap_ros2`` decoder, matches the counts of metadata.yaml."""
    import yaml
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9
    expected = {t["topic_metadata"]["name"]: t["message_count"]
                for t in info["topics_with_message_count"]}
    for t in info["topics_with_message_count"]:
        meta = t["topic_metadata"]
        assert meta["type_description_hash"].startswith("RIHS01_"), meta
        assert meta["offered_qos_profiles"], meta
    assert sum(expected.values()) == info["message_count"] > 0
    counts: dict[str, int] = {}
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    assert counts == expected
    counts = {}
    with open(bag / "bag_0.mcap", "rb") as f:
        for _, channel, _, decoded in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            assert decoded is not None
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts == expected


FAULTS_SOON = ["bottle_sim.sim.faults.skin_pause_at_s=[1.0]",
               "bottle_sim.sim.faults.noise_burst_at_s=[1.5]",
               "bottle_sim.sim.faults.tactels_die_at_s=[2.0]",
               "bottle_sim.sim.faults.lift_at_s=[2.5]", "bottle_sim.sim.faults.lift_s=0.5"]


def _truth_by_rosbags(bag) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(stamp [s], c [m], gap [m]) of every /sim/contact_truth message, read and deserialised
    by rosbags (not by this package's reader or codecs), in stamp order."""
    from rosbags.highlevel import AnyReader

    rows = []
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == "/sim/contact_truth"]
        for connection, _, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            rows.append((stamp, msg.pose.pose.position.x, msg.pose.pose.position.z))
    t, c, gap = np.array(sorted(rows)).T
    return t, c, gap


def _errors_by_hand(t, c, gap, reference_m: float, until_s: float = np.inf) -> dict:
    """RMS and largest |c - c_ref| up to ``until_s``, for a run that stayed on the skin
    (asserted: in contact and on the 0.27 m forearm throughout), straight from the truth."""
    keep = t <= until_s
    assert np.all(np.abs(gap[keep]) < 0.005) and np.all((c[keep] >= 0) & (c[keep] <= 0.27))
    e = c[keep] - reference_m
    return {"rms": float(np.sqrt(np.mean(e**2))), "max": float(np.abs(e).max()),
            "samples": int(keep.sum())}


C_REF_M = 0.13  # the set point both bottle experiment files give their controller


def _node_states(bag) -> list[tuple[str, int, str]]:
    """(status name, level, message) of every node state on /diagnostics, in bag order."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    from tactile_servo.ros.bag import read_messages

    out = []
    for m in read_messages(bag):
        if m.topic == "/diagnostics":
            for s in deserialize_message(m.data, DiagnosticArray).status:
                if s.name.endswith(": state"):
                    out.append((s.name, s.level[0], s.message))
    return out


def test_sensor_faults_in_the_graph_equal_in_process_and_show_in_the_bag(tmp_path):
    """Every fault the simulator injects, in lockstep through the graph: the run equals the
    in-process one to the last digit (the faults are part of the one pipeline), the bottle stays
    on, and the bag shows each fault and what each node did about it."""
    path = "config/experiments/faults/bottle_pid_sensor_faults.yaml"
    graph = run(path, tmp_path / "graph", seed=2, duration_s=3.5, sets=FAULTS_SOON)
    in_process = run(path, None, driver="in-process", seed=2, duration_s=3.5, sets=FAULTS_SOON)
    _same(graph, in_process, *TOLERANCE["bottle_pid"])
    assert not graph["bottle_fell"], graph
    kinds = [(e["kind"], e["edge"]) for e in graph["fault_events"]]
    assert kinds == [("skin_pause", "start"), ("skin_pause", "end"), ("noise_burst", "start"),
                     ("noise_burst", "end"), ("tactels_die", "start"), ("lift", "start"),
                     ("lift", "end")]
    # 25 frames fewer (100 ms at 250 Hz): the pause swallowed them (the simulator did not wait
    # for their answers)
    assert graph["message_counts"]["/skin/frame"] == 875 - 25
    states = _node_states(tmp_path / "graph" / "bag")
    pid = [msg for name, _, msg in states if name == "pid_controller: state"]
    features = [msg for name, _, msg in states if name == "tactile_features: state"]
    assert any(m.startswith("input gap") for m in pid), pid  # after the pause
    assert any(m.startswith("no contact") for m in pid), pid  # the lift
    assert pid[-1] == "servoing", pid  # back after the bottle was put down
    assert any(m.startswith("noisy frame") for m in features), features
    assert any("found dead" in m for m in features), features
    assert "0 command timeouts" in (tmp_path / "graph" / "logs" / "bottle_sim.log").read_text()


def test_killed_nodes_in_real_time_halt_the_arm_safely_and_a_killed_recorder_leaves_its_bag(
        tmp_path):
    """Real time, every node its own process: the controller is killed (SIGKILL) and started
    again, later the recorder is killed. The IK finds the tilt stale and levels the forearm, the
    new controller takes over, no joint command is NaN or beyond the limits, and the bag, cut
    where the recorder died, is repaired and read by rosbags and mcap_ros2."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from tactile_servo.core.bottle.forearm_ik import ForearmIk, IkConfig, StaleCommandConfig
    from tactile_servo.core.robot import ARM_JOINT_NAMES, arm_urdf_path
    from tactile_servo.ros.bag import read_messages, stamp_ns

    faults = 'experiment.process_faults=["pid_controller@2.0+0.0", "bag_recorder@9.0"]'
    path = "config/experiments/faults/bottle_pid_restarts.yaml"
    # the faults of this test, sooner: an experiment-section override is a file of its own
    variant = tmp_path / "restarts.yaml"
    variant.write_text(f"experiment:\n  ros__parameters:\n    extends: {path}\n"
                       f"    name: restarts_test\n    {faults.partition('=')[0].split('.')[1]}: "
                       f"{faults.partition('=')[2]}\n")
    metrics = run(variant, tmp_path / "run", duration_s=10.0, realtime=True)
    events = [(e["node"], e["event"]) for e in metrics["process_faults"]]
    assert events == [("pid_controller", "killed"), ("pid_controller", "restarted"),
                      ("bag_recorder", "killed")]
    bag = tmp_path / "run" / "bag"
    assert 8.0 - 0.3 < metrics["bag_ends_s"] <= 9.1  # flushed at least once a second
    _bag_reads_with_rosbags_and_mcap_ros2(bag)  # repaired: summary and metadata.yaml
    states = [msg for name, _, msg in _node_states(bag) if name == "forearm_ik: state"]
    stale = states.index("tilt command stale: levelling the forearm")
    assert "following the tilt command" in states[stale:], states  # the new controller
    ik = ForearmIk(arm_urdf_path(), IkConfig(), ARM_JOINT_NAMES, np.zeros(7))
    q = np.array([list(deserialize_message(m.data, JointState).position)
                  for m in read_messages(bag) if m.topic == "/joint_commands"])
    assert len(q) > 1000 and np.all(np.isfinite(q))
    assert np.all(q >= ik.lower - 1e-9) and np.all(q <= ik.upper + 1e-9)
    tilts = [m for m in read_messages(bag) if m.topic == "/controller/forearm_tilt"]
    after = [m for m in tilts if m.log_time_ns > 3.0e9]
    assert after, "the restarted controller never answered"
    # while no controller answered, the forearm went level at the set rate and stayed there
    t_tilt = np.sort([stamp_ns(m.data) * 1e-9 for m in tilts])
    gap = int(np.argmax(np.diff(t_tilt)))
    down_from, down_to = t_tilt[gap], t_tilt[gap + 1]
    assert down_to - down_from > 0.2  # the controller was down
    commands = sorted((stamp_ns(m.data) * 1e-9, m) for m in read_messages(bag)
                      if m.topic == "/joint_commands")
    t_q = np.array([t for t, _ in commands])
    spell = (t_q > down_from) & (t_q < down_to)
    alpha = np.array([ik.tilt(np.array(deserialize_message(m.data, JointState).position))
                      for (_, m), inside in zip(commands, spell) if inside])
    rate = StaleCommandConfig().level_rate_rad_s  # no experiment file sets another
    t_spell = t_q[spell]
    assert len(alpha) > 10
    steps = np.abs(np.diff(np.abs(alpha)))
    assert np.all(np.diff(np.abs(alpha)) <= 1e-4), "the tilt moved away from level"
    assert np.all(steps <= rate * np.diff(t_spell) + 1e-3), "faster than the levelling rate"
    if t_spell[-1] - t_spell[0] > abs(alpha[0]) / rate + 0.1:
        assert abs(alpha[-1]) < 1e-3, alpha[-1]  # level, well before the controller was back


def test_pad_teach_and_follow_through_the_graph_equal_in_process(tmp_path):
    """Paper 001's graph (pad_sim, pad_teacher or jacobian_servo, pad_ik, bag_recorder), in
    lockstep: a teach run over 30 mm of object 1 gives the in-process demonstration to the last
    bit, and the servo then matches its 300 steps with the graph's metrics equal to the
    in-process run's; both bags read with rosbags and mcap_ros2."""
    from tactile_servo.core.pad.jacobian_servo import Demonstration

    teach = "config/experiments/jacobian_teach_object1.yaml"
    short = ["pad_teacher.motion.length_m=0.03"]
    g = run(teach, tmp_path / "teach_graph", duration_s=4.5, sets=short)
    p = run(teach, tmp_path / "teach_in_process", driver="in-process", duration_s=4.5, sets=short)
    a = Demonstration.load(tmp_path / "teach_graph" / "demonstration.npz")
    b = Demonstration.load(tmp_path / "teach_in_process" / "demonstration.npz")
    assert g["teach_steps"] == p["teach_steps"] == a.steps == 300
    assert np.array_equal(a.images, b.images) and np.array_equal(a.taught_poses, b.taught_poses)
    _bag_reads_with_rosbags_and_mcap_ros2(tmp_path / "teach_graph" / "bag")

    follow = "config/experiments/jacobian_object1.yaml"
    sets = [f"jacobian_servo.demonstration_file={tmp_path / 'teach_graph' / 'demonstration.npz'}"]
    graph = run(follow, tmp_path / "graph", duration_s=6.0, sets=sets)
    in_process = run(follow, tmp_path / "in_process", driver="in-process", duration_s=6.0,
                     sets=sets)
    assert graph["completed"] and graph["steps_matched"] == 300, graph
    _same(graph, in_process, 0.0, 0.0)
    counts = graph["message_counts"]
    assert counts["/pad/image"] == counts["/controller/jacobian_status"] == \
        counts["/pad/cmd_twist"] == counts["/joint_commands"] == 600, counts
    _bag_reads_with_rosbags_and_mcap_ros2(tmp_path / "graph" / "bag")
    _same_from_bag_alone(tmp_path / "graph", tmp_path / "analyzed")  # the pad's report
    _layout_plots_fields_of("pad.json", tmp_path / "graph" / "bag")  # the pad's live view


def _same_from_bag_alone(run_dir, target):
    """``tactile-servo analyze`` on a copy of the run's bag, away from its run folder (no
    logs, no metrics, no experiment file needed): the live metrics.json, every value."""
    import shutil

    from tactile_servo.analysis.report import REPORT_NAME, analyze_bag

    copy = target / "copied_bag"
    shutil.copytree(run_dir / "bag", copy)
    analyze_bag(copy, target / "report")
    live = json.loads((run_dir / "metrics.json").read_text())
    assert json.loads((target / "report" / "metrics.json").read_text()) == live
    page = (target / "report" / REPORT_NAME).read_text()
    assert page.count("data:image/png;base64,") == len(list(run_dir.glob("*.png"))) > 0
    assert "cut short" not in page
    return page


@pytest.mark.parametrize("name", ["bottle_pid", "bottle_ddmpc"])
def test_metrics_from_the_bag_alone_equal_the_live_ones(tmp_path, graph_run, name):
    """``analyze`` on the bag alone gives the run's metrics.json, and its errors are those of
    the ground truth in the bag, recomputed here with rosbags and numpy."""
    out, live = graph_run(name)
    page = _same_from_bag_alone(out, tmp_path)
    assert live["reference_m"] == C_REF_M and not live["bottle_fell"]
    by_hand = _errors_by_hand(*_truth_by_rosbags(out / "bag"), C_REF_M)
    assert by_hand["samples"] == live["message_counts"]["/sim/contact_truth"] > 0
    assert live["rms_position_error_m"] == pytest.approx(by_hand["rms"], rel=1e-12)
    assert live["max_abs_position_error_m"] == pytest.approx(by_hand["max"], rel=1e-12)
    figures = {p.name for p in (tmp_path / "report").glob("*.png")}
    expected = {"run.png", "velocity_noise.png"} | ({"ddmpc_status.png"}
                                                   if name == "bottle_ddmpc" else set())
    assert figures == expected
    assert "rms_position_error_m" in page and "bottle_fell" in page


def test_a_bag_cut_short_is_analysed_as_far_as_it_goes(tmp_path, graph_run):
    """The bag file cut at 60 % of its bytes, as a killed recorder leaves it (no summary, no
    metadata.yaml): the analysis covers what is there, says where it ends, and leaves what it
    cannot decide unknown."""
    from tactile_servo.analysis.report import analyze_bag

    out, live = graph_run("bottle_pid")
    data = (out / "bag" / "bag_0.mcap").read_bytes()
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "bag_0.mcap").write_bytes(data[:int(0.6 * len(data))])
    metrics = analyze_bag(tmp_path / "bag", tmp_path / "report")
    assert 0.5 < metrics["bag_ends_s"] < 2.5, metrics["bag_ends_s"]
    assert metrics["message_counts"]["/skin/frame"] < live["message_counts"]["/skin/frame"]
    page = (tmp_path / "report" / "report.html").read_text()
    assert f"ends at sim time {metrics['bag_ends_s']:.3f} s of 3 s" in page
    # what the bag cannot decide is unknown, in words; time on the skin is what it covers
    assert live["bottle_fell"] is False and metrics["bottle_fell"] is None
    assert "no fall up to there" in metrics["unknown"]["bottle_fell"]
    assert "<code>bottle_fell</code>: unknown" in page
    assert metrics["time_on_skin_s"] <= metrics["bag_ends_s"] < live["time_on_skin_s"]
    assert "is unreadable from byte" in " ".join(metrics["bag_damaged"]["where"])
    # the part it covers scores as the whole run's truth cut at the same sim time
    cut = _errors_by_hand(*_truth_by_rosbags(out / "bag"), C_REF_M, metrics["bag_ends_s"])
    assert cut["samples"] == metrics["message_counts"]["/sim/contact_truth"]
    assert metrics["rms_position_error_m"] == pytest.approx(cut["rms"], rel=1e-12)
    assert metrics["max_abs_position_error_m"] == pytest.approx(cut["max"], rel=1e-12)


def test_damaged_copies_of_a_recorded_bag_are_refused_in_one_line_or_analysed_honestly(
        graph_run):
    """The fast form of ``tactile-servo bench fuzz-bags``: copies of a recorded run's bag cut,
    with flipped bytes, reordered chunks and stamps out of order; no outcome contradicts the
    untouched run's (each is right or unknown), no traceback."""
    from tactile_servo.bench.fuzz_bags import MUTATIONS, fuzz_bags

    out, live = graph_run("bottle_pid")
    counts = fuzz_bags(out / "bag", cases=48, seed=7, progress=False)
    assert counts.false == 0 and counts.tracebacks == 0, counts.examples
    assert counts.cases == 48 and set(counts.per_mutation) == set(MUTATIONS)
    assert counts.honest > 0 and counts.refused > 0  # both kinds of answer were exercised


def test_add_tf_on_damaged_bags_copies_what_is_sound_or_refuses_in_one_line(
        tmp_path, graph_run, capsys):
    import numpy as np

    from tactile_servo.bench.fuzz_bags import MUTATIONS, mutate
    from tactile_servo.cli import main as cli_main

    out, _ = graph_run("bottle_pid")
    rng = np.random.default_rng(11)
    for k in range(12):
        case = tmp_path / f"case-{k}"
        mutate(out / "bag", MUTATIONS[k % len(MUTATIONS)], rng, case)
        code = cli_main(["add-tf", str(case), "--out", str(tmp_path / f"tf-{k}")])
        err = [line for line in capsys.readouterr().err.splitlines()
               if line.startswith("tactile-servo ")]
        assert code == 0 or (code == 2 and len(err) == 1), (k, code, err)


def test_replay_on_damaged_copies_of_a_bag_replays_what_is_sound_or_refuses_in_one_line(
        tmp_path, graph_run):
    """``tactile-servo replay`` (a process of its own, as a user runs it) on copies of a bag
    cut, flipped, with chunks reordered and stamps out of order: it replays the readable part
    (saying where the bag is damaged) with every replayed message equal to the recorded one,
    or refuses in one line (exit 2: stamps of an input going backwards, no description)."""
    import subprocess

    import numpy as np

    from tactile_servo.bench.fuzz_bags import MUTATIONS, mutate

    out, _ = graph_run("bottle_pid")
    rng = np.random.default_rng(5)
    answers = {"replayed": 0, "refused": 0}
    for k in range(8):
        kind = MUTATIONS[k % len(MUTATIONS)]
        case, target = tmp_path / f"case-{k}", tmp_path / f"replay-{k}"
        mutate(out / "bag", kind, rng, case)
        # the timeout only keeps a hang from hanging the suite: a replay here takes seconds
        result = subprocess.run([sys.executable, "-m", "tactile_servo.cli", "replay", str(case),
                                 "--nodes", "tactile_features", "--out", str(target),
                                 "--answer-timeout", "0.5"],
                                capture_output=True, text=True, timeout=600)
        said = [line for line in result.stderr.splitlines() if line.startswith("tactile-servo")]
        if result.returncode == 2:
            assert len(said) == 1 and "Traceback" not in result.stderr, (k, kind, result.stderr)
            answers["refused"] += 1
            continue
        assert result.returncode == 0, (k, kind, result.stderr[-2000:])
        report = json.loads((target / "replay.json").read_text())
        assert report["answer_timeouts"] == {}, (k, kind)
        features = report["topics"]["/tactile/features"]
        assert features["equal"] == features["recorded"] == features["replayed"], (k, kind)
        assert bool(report["bag_damaged"]) == ("the bag is damaged" in result.stderr)
        answers["replayed"] += 1
    assert answers["replayed"] and answers["refused"], answers


def test_replay_stops_when_the_recorded_answers_cannot_come(tmp_path, graph_run):
    """A bag whose features are stamped a second before the frames that made them: each frame
    waits for answers to frames not yet fed. The replay stops after a run of timed-out inputs
    (ReplayStalled, exit 1 at the command line) instead of waiting out every one."""
    from tactile_servo.ros import topics
    from tactile_servo.ros.bag import BagWriter, bag_topics, read_messages
    from tactile_servo.tools.lockstep_feeder import STALLED_INPUTS, ReplayStalled
    from tactile_servo.tools.replay import replay_nodes

    out, _ = graph_run("bottle_pid")
    bag = tmp_path / "early"
    writer = BagWriter(bag, flush_period_s=1e9)
    for topic, info in bag_topics(out / "bag").items():
        writer.add_topic(topic, info.type, info.qos)
    shifted = 0
    for m in read_messages(out / "bag"):
        data = m.data
        if m.topic == "/" + topics.FEATURES:
            sec, nsec = struct.unpack("<iI", data[4:12])
            t = max(sec + nsec * 1e-9 - 1.0, 0.0)
            data = data[:4] + struct.pack("<iI", int(t), round((t % 1.0) * 1e9) % 10**9) + data[12:]
            shifted += 1
        writer.write(m.topic, data, m.log_time_ns, m.publish_time_ns)
    writer.close()
    assert shifted == 750
    with pytest.raises(ReplayStalled, match=f"{STALLED_INPUTS} inputs in a row"):
        replay_nodes(bag, ["tactile_features"], tmp_path / "replay", answer_timeout_s=0.05,
                     progress=False)


def test_replaying_nodes_on_a_bag_gives_their_recorded_outputs_until_a_parameter_changes(
        tmp_path, graph_run):
    """tactile-servo replay: the features on the recorded frames, and the PID with the IK in
    open loop on the recorded features, give the recorded messages exactly; another FIR
    cut-off changes the velocity and nothing else of the features; the new bag is analysed."""
    from tactile_servo.tools.replay import replay_nodes

    out, _ = graph_run("bottle_pid")
    same = replay_nodes(out / "bag", ["tactile_features"], tmp_path / "features")
    assert same["inputs"] == ["/skin/frame", "/skin/layout"]
    assert same["topics"]["/tactile/features"] == {"recorded": 750, "replayed": 750,
                                                   "equal": 750, "max_abs_difference": {}}
    assert same["answer_timeouts"] == {}
    loop = replay_nodes(out / "bag", ["pid_controller", "forearm_ik"], tmp_path / "pid")
    assert loop["inputs"] == ["/tactile/features"]
    for topic in ("/controller/forearm_tilt", "/joint_commands"):
        assert loop["topics"][topic]["equal"] == loop["topics"][topic]["recorded"] == 750
    other = replay_nodes(out / "bag", ["tactile_features"], tmp_path / "fir5",
                         ["tactile_features.velocity.fir_cutoff_hz=5.0"])
    features = other["topics"]["/tactile/features"]
    assert features["replayed"] == 750 and features["equal"] < 10
    assert list(features["max_abs_difference"]) == ["twist.twist.linear.x"], features
    assert other["metrics"]["message_counts"]["/tactile/features"] == 750
    assert (tmp_path / "fir5" / "report.html").is_file()


def test_the_foxglove_layout_plots_fields_the_graph_records(graph_run):
    """Every plotted message path of config/foxglove/tactile_servo.json names a topic of a
    DDMPC run's bag and a field its messages have (a typo would draw an empty plot)."""
    out, _ = graph_run("bottle_ddmpc")
    _layout_plots_fields_of("tactile_servo.json", out / "bag")


def _layout_plots_fields_of(layout_name: str, bag) -> None:
    """Every Plot panel's message path of a Foxglove layout resolves to a float in the first
    message of its topic in ``bag``; every Image panel's topic is in the bag."""
    import re

    from rclpy.serialization import deserialize_message

    from tactile_servo.paths import config_dir
    from tactile_servo.ros.bag import message_class, read_messages

    layout = json.loads((config_dir() / "foxglove" / layout_name).read_text())
    paths = [p["value"] for key, panel in layout["configById"].items()
             if key.startswith("Plot!") for p in panel["paths"]]
    assert len(paths) >= 6
    first = {}
    for m in read_messages(bag):
        first.setdefault(m.topic, m)
    images = [panel["imageMode"]["imageTopic"] for key, panel in layout["configById"].items()
              if key.startswith("Image!")]
    assert images and all(t in first for t in images)
    for path in paths:
        topic, _, fields = path.partition(".")
        assert topic in first, path
        value = deserialize_message(first[topic].data, message_class(first[topic].type))
        for name, index in re.findall(r"(\w+)(?:\[(\d+)\])?", fields):
            value = getattr(value, name)
            if index:
                value = value[int(index)]
        assert isinstance(value, float), (path, value)


def test_a_bag_without_its_description_says_so_and_is_analysed_with_one_given(tmp_path,
                                                                              graph_run):
    from tactile_servo.analysis.recording import read_description
    from tactile_servo.analysis.report import analyze_bag
    from tactile_servo.ros.bag import BagWriter, bag_topics, read_messages
    from tactile_servo.ros.topics import DESCRIPTION
    from tactile_servo.spec.run_description import DescriptionError

    out, live = graph_run("bottle_pid")
    live = json.loads(json.dumps(live))  # a copy: the fixture's run is shared
    stripped = BagWriter(tmp_path / "bag")
    for topic, info in bag_topics(out / "bag").items():
        if topic != DESCRIPTION:
            stripped.add_topic(topic, info.type, info.qos)
    for m in read_messages(out / "bag"):
        if m.topic != DESCRIPTION:
            stripped.write(m.topic, m.data, m.log_time_ns)
    stripped.close()
    with pytest.raises(DescriptionError, match="--experiment"):
        read_description(tmp_path / "bag")
    metrics = json.loads(json.dumps(analyze_bag(tmp_path / "bag", tmp_path / "report",
                                                 read_description(out / "bag"))))
    counts = live.pop("message_counts")
    counts.pop(DESCRIPTION)
    assert metrics.pop("message_counts") == counts and metrics == live


def test_the_nodes_of_a_launch_file_started_as_listed_give_the_runners_metrics(tmp_path):
    """What ``ros2 launch tactile_servo bottle_pid.launch.xml`` does, without the runner: every
    node at once, each with the file's params files and parameters; the simulator's start-up
    gate orders them. The bag (scored with the experiment file, as ``analyze --experiment``
    does: no runner published a description) gives the runner's metrics to the last digit."""
    from pathlib import Path

    from tactile_servo.analysis.report import analyze_bag
    from tactile_servo.run.processes import NodeProcess, isolate_ros_environment
    from tactile_servo.spec.experiment import load_experiment
    from tactile_servo.spec.run_description import RunDescription
    from tactile_servo.tools.launch_files import read_launch

    launch = Path(__file__).resolve().parents[2] / "launch" / "bottle_pid.launch.xml"
    bag = tmp_path / "launched" / "bag"
    nodes = read_launch(launch, {"seed": "2", "duration": "3.0", "bag": str(bag)})
    isolate_ros_environment()
    (tmp_path / "logs").mkdir()
    procs = {n.name: NodeProcess(n.executable, n.params_files, n.params,
                                 log_path=tmp_path / "logs" / f"{n.name}.log") for n in nodes}
    try:
        assert procs["bottle_sim"].wait(timeout=180) == 0, procs["bottle_sim"].output()
    finally:
        codes = {name: p.stop() for name, p in reversed(list(procs.items()))}
    assert all(c == 0 for c in codes.values()), codes
    exp = load_experiment("config/experiments/bottle_pid.yaml")
    description = RunDescription.of(exp, seed=2, duration_s=3.0, realtime=False,
                                    layout="launch", overrides={n.name: n.params for n in nodes})
    launched = analyze_bag(bag, tmp_path / "launched", description)
    runner = run("config/experiments/bottle_pid.yaml", tmp_path / "runner", seed=2,
                 duration_s=3.0)
    assert launched["message_counts"]["/skin/frame"] == 750
    _same(launched, runner, *TOLERANCE["bottle_pid"])


def test_a_node_that_refuses_its_parameters_ends_the_run_with_its_own_reason(tmp_path, capsys):
    """The runner watches its children while the graph starts: the PID exits on a gain out of
    range, and the run ends (exit code 2) in one line quoting the node's reason."""
    from tactile_servo.cli import main

    code = main(["experiment", "config/experiments/bottle_pid.yaml", "--out", str(tmp_path),
                 "--set", "pid_controller.pid.kp=-5"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("tactile-servo experiment: error: node pid_controller exited with "
                              "code 2: pid_controller: invalid parameter: parameter 'pid.kp' = "
                              "-5.0 is invalid: allowed [0, 1000] rad/m"), err
    assert "Traceback" not in "\n".join(err)


def test_the_chain_with_intra_process_delivery_equals_in_process(tmp_path):
    """The controller chain in one container whose nodes hand their messages over directly
    (features -> DDMPC -> IK in one callback): the same DDMPC run, to the last digit, and the
    bag still gets every message of the chain through the middleware."""
    path = "config/experiments/bottle_ddmpc.yaml"
    chain = run(path, tmp_path / "chain", seed=2, duration_s=3.0, sets=PUSH, layout="chain",
                intra_process=True)
    in_process = run(path, None, driver="in-process", seed=2, duration_s=3.0, sets=PUSH)
    _same(chain, in_process, *TOLERANCE["bottle_ddmpc"])
    counts = chain["message_counts"]
    for topic in ("/tactile/features", "/controller/forearm_tilt", "/joint_commands"):
        assert counts[topic] == 750, (topic, counts)
    log = (tmp_path / "chain" / "logs" / "chain.log").read_text()
    assert "intra-process: /tactile/features from tactile_features to ddmpc_controller" in log


BALL_PUSH = ["ball_sim.sim.world.disturbance.times_s=[1.0]",
             "ball_sim.sim.world.disturbance.impulses_x_n_s=[0.003]",
             "ball_sim.sim.world.disturbance.impulses_y_n_s=[-0.003]"]


@pytest.mark.parametrize("name", ["ball_pid", "ball_ddmpc"])
def test_the_ball_through_the_graph_equals_in_process(tmp_path, name):
    """The two-dimensional servo, one pipeline, two drivers: the graph's metrics equal the
    in-process loop's to the last digit on a run with a push across and along; the bag (with
    the roll command and the lateral velocity in it) reads with rosbags and mcap_ros2."""
    from tactile_servo.analysis.bottle import series_from_bag

    path = f"config/experiments/{name}.yaml"
    graph = run(path, tmp_path / "graph", seed=2, duration_s=3.0, sets=BALL_PUSH)
    in_process = run(path, tmp_path / "in_process", driver="in-process", seed=2,
                     duration_s=3.0, sets=BALL_PUSH)
    assert graph["layout"] == "processes" and in_process["layout"] == "in-process"
    assert not graph["fell"] and graph["max_abs_position_error_m"] > 0.002  # pushed
    _same(graph, in_process, 0.0, 0.0)
    bag = tmp_path / "graph" / "bag"
    _bag_reads_with_rosbags_and_mcap_ros2(bag)
    s = series_from_bag(bag)
    assert len(s.roll) == len(s.alpha) > 700 and np.all(np.isfinite(s.roll))
    assert np.abs(s.roll).max() > 0.0 and np.abs(s.vl_meas).max() > 0.0
    assert np.abs(s.l_true).max() > 0.001  # the push across moved it
