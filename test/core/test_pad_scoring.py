"""Scoring with known answers, computed by hand from synthetic series: paper 001's pad runs
(tactile_servo.analysis.pad.score) and the ball's two-axis metrics. No ROS."""
import numpy as np
import pytest

from tactile_servo.analysis.pad import PadSeries, score
from tactile_servo.core.ball.metrics import compute_ball_metrics
from tactile_servo.core.pad.jacobian_servo import Demonstration
from tactile_servo.paths import resolve_config_path
from tactile_servo.spec.experiment import load_experiment

STEPS, RATE_HZ = 4, 10.0
# the taught joint positions (y, z, roll): 10 mm of y per step at z 2 mm, roll 0, where the
# pad's kinematics move the face's y and z exactly as the stages (checked below)
TAUGHT = np.array([[0.010 * k, 0.002, 0.0] for k in range(1, STEPS + 1)])


def _status(t, step, status="FOLLOWING", ncc=0.5, update="none"):
    return {"t": t, "step": step, "status": status, "ncc": ncc, "update": update}


@pytest.fixture
def servo_run(tmp_path):
    """A follow run's experiment with a 4-step demonstration, and its series: images at 10 Hz
    from t = 1.0 s, the steps matched at 1.2, 1.3, 1.5 and 1.6 s (NCC 0.91, 0.95, 0.93, 0.97),
    COMPLETE with the last; the stages 3 mm off in y and 4 mm in z at the second match and on
    the taught pose at the others."""
    demo = Demonstration(np.ones((STEPS, 5, 8)), RATE_HZ, "synthetic", TAUGHT)
    demo.save(tmp_path / "demo.npz")
    exp = load_experiment(resolve_config_path("config/experiments/jacobian_object1.yaml"))
    overrides = {"jacobian_servo": {"demonstration_file": str(tmp_path / "demo.npz")}}
    rows = [_status(1.0, 0, ncc=0.2), _status(1.1, 0, ncc=0.6),
            _status(1.2, 1, ncc=0.91, update="rls"), _status(1.3, 2, ncc=0.95, update="rls"),
            _status(1.4, 2, ncc=0.7), _status(1.5, 3, ncc=0.93),
            _status(1.6, 4, "COMPLETE", ncc=0.97)]
    t_joints = np.round(np.arange(1.0, 1.65, 0.05), 3)
    q = np.zeros((len(t_joints), 3))
    for t_match, step in ((1.2, 1), (1.3, 2), (1.5, 3), (1.6, 4)):
        q[np.searchsorted(t_joints, t_match)] = TAUGHT[step - 1]
    q[np.searchsorted(t_joints, 1.3)] += [0.003, 0.004, 0.0]  # 5 mm off at step 2's match
    force = np.array([1.0, 4.5, 2.0])
    series = PadSeries(np.round(np.arange(1.0, 1.65, 0.1), 3), np.zeros((7, 5, 8)), t_joints, q,
                       np.array([1.0, 1.3, 1.6]), force, np.zeros(0), np.zeros((0, 3)), rows)
    return exp, overrides, series


def test_the_pad_kinematics_move_the_face_as_the_stages_at_zero_roll():
    from tactile_servo.analysis.pad import poses

    face = poses(np.array([[0.0, 0.0, 0.0], [0.013, 0.024, 0.0]]))
    assert face[1] - face[0] == pytest.approx([0.013, 0.024, 0.0], abs=1e-12)


def test_a_completed_pad_run_scores_as_computed_by_hand(servo_run):
    exp, overrides, series = servo_run
    m = score(series, exp, seed=3, duration_s=2.0, wall_time_s=0.5, overrides=overrides)
    assert m["steps_total"] == 4 and m["steps_matched"] == 4
    assert m["completed"] is True and m["final_status"] == "COMPLETE"
    assert m["failed_step"] is None
    assert m["teach_duration_s"] == pytest.approx(4 / 10.0)
    assert m["time_to_complete_s"] == pytest.approx(0.6)  # 1.6 - 1.0
    assert m["time_ratio"] == pytest.approx(0.6 / 0.4)
    assert m["tracked_y_m"] == pytest.approx(0.040 - 0.010)  # taught y of step 4 - step 1
    # NCC at the four switches: 0.91, 0.95, 0.93, 0.97 (not at the images between)
    assert m["ncc_at_switch"] == pytest.approx({"min": 0.91, "median": 0.94})
    # path error: 0, 5 mm (3-4-5), 0, 0 at the matches
    assert m["path_error_m"]["max"] == pytest.approx(0.005, abs=1e-12)
    assert m["path_error_m"]["rms"] == pytest.approx(np.sqrt(0.005**2 / 4), abs=1e-12)
    assert m["path_roll_error_rad"]["max"] == pytest.approx(0.0, abs=1e-12)
    assert m["max_contact_force_n"] == 4.5
    assert m["realtime_factor"] == pytest.approx(4.0)
    assert m["jacobian_updates"] == {"none": 5, "rls": 2}


def test_a_pad_run_that_fails_a_step_is_not_complete_and_scores_what_it_matched(servo_run):
    exp, overrides, series = servo_run
    series.status = series.status[:4] + [_status(1.4, 2, "FAILED", ncc=0.4)]
    m = score(series, exp, seed=3, duration_s=2.0, wall_time_s=0.5, overrides=overrides)
    assert m["steps_matched"] == 2 and m["completed"] is False
    assert m["final_status"] == "FAILED" and m["failed_step"] == 2
    assert m["time_to_complete_s"] is None and m["time_ratio"] is None
    assert m["tracked_y_m"] == pytest.approx(0.020 - 0.010)
    assert m["ncc_at_switch"] == pytest.approx({"min": 0.91, "median": 0.93})
    assert m["path_error_m"]["max"] == pytest.approx(0.005, abs=1e-12)
    assert m["path_error_m"]["rms"] == pytest.approx(np.sqrt(0.005**2 / 2), abs=1e-12)


def test_a_pad_run_that_never_matched_has_no_path_error_and_tracked_nothing(servo_run):
    exp, overrides, series = servo_run
    series.status = series.status[:2]
    m = score(series, exp, seed=3, duration_s=2.0, wall_time_s=0.0, overrides=overrides)
    assert m["steps_matched"] == 0 and m["tracked_y_m"] == 0.0
    assert m["ncc_at_switch"] is None and m["path_error_m"] is None
    assert m["realtime_factor"] is None


# -- the ball ------------------------------------------------------------------------------
T = np.round(np.arange(0.0, 4.0, 0.01), 6)


def _ball(c, lat, gap=None, alpha=None, roll=None, pushes=(1.0,)):
    zeros = np.zeros_like(T)
    return compute_ball_metrics(
        controller="x", seed=0, t=T, c_true=c, l_true=lat, gap=zeros if gap is None else gap,
        t_cmd=T, alpha=zeros if alpha is None else alpha, roll=zeros if roll is None else roll,
        reference_m=0.13, reference_lateral_m=0.0, disturbance_times_s=list(pushes),
        duration_s=4.0, wall_time_s=2.0, settling_band_m=0.005)


def test_ball_metrics_are_the_distance_in_the_plane_and_each_axis():
    c = np.full_like(T, 0.13)
    lat = np.zeros_like(T)
    pushed = (T >= 1.0) & (T < 1.5)  # 3.6 mm along and 4.8 mm across for 0.5 s: 6 mm away
    c[pushed] += 0.0036
    lat[pushed] -= 0.0048
    alpha = np.where(T >= 2.0, 0.01, 0.0)  # one step of 0.01 rad in pitch
    roll = np.where((T >= 2.0) & (T < 3.0), -0.02, 0.0)  # out and back, 0.02 rad each way
    m = _ball(c, lat, alpha=alpha, roll=roll)
    share = pushed.mean()  # 50 of 400 samples
    assert not m.fell and m.time_on_skin_s == 4.0
    assert m.max_abs_position_error_m == pytest.approx(0.006)
    assert m.rms_position_error_m == pytest.approx(0.006 * np.sqrt(share))
    assert m.rms_along_m == pytest.approx(0.0036 * np.sqrt(share))
    assert m.rms_across_m == pytest.approx(0.0048 * np.sqrt(share))
    assert m.pitch_total_variation_rad == pytest.approx(0.01)
    assert m.roll_total_variation_rad == pytest.approx(0.04)
    assert m.command_total_variation_rad == pytest.approx(0.05)
    # the same steps on 50 Hz samples of the held commands
    assert m.command_total_variation_common_rate_rad == pytest.approx(0.05)
    # 6 mm: outside the 5 mm band until the push ends (each axis alone is inside it)
    assert m.settling_time_s[0] == pytest.approx(0.5, abs=1e-9)
    assert m.realtime_factor == 2.0


def test_a_ball_that_rolls_off_an_edge_falls_there_and_its_push_is_unsettled():
    c = np.full_like(T, 0.13)
    lat = np.zeros_like(T)
    lat[T >= 2.5] = 0.05  # past the 40 mm half width
    m = _ball(c, lat)
    assert m.fell and m.time_on_skin_s == pytest.approx(2.5)
    assert m.settling_time_s == [None]
    assert m.rms_position_error_m == pytest.approx(0.0)  # on the set point until it fell
    settled = _ball(np.where((T >= 1.0) & (T < 1.8), 0.14, 0.13), np.zeros_like(T))
    assert not settled.fell and settled.settling_time_s[0] == pytest.approx(0.8, abs=1e-9)


def test_a_pad_run_with_no_status_scored_and_a_switch_after_the_last_joint_sample(servo_run):
    exp, overrides, series = servo_run
    empty = PadSeries(series.t_image, series.images, series.t_joints, series.q,
                      series.t_contact, series.force_n, series.t_twist, series.velocity, [])
    m = score(empty, exp, seed=3, duration_s=2.0, wall_time_s=0.5, overrides=overrides)
    assert m["steps_matched"] == 0 and m["tracked_y_m"] == 0.0 and m["final_status"] is None
    assert m["ncc_at_switch"] is None and m["path_error_m"] is None
    assert m["jacobian_updates"] == {}
    # the stages' last sample before the final switch: a switch later than every joint stamp
    # is measured at the last one (here 5 mm off the taught pose)
    series.t_joints, series.q = series.t_joints[:-1], series.q[:-1]
    series.q[-1] = TAUGHT[3] + [0.0, 0.005, 0.0]
    m = score(series, exp, seed=3, duration_s=2.0, wall_time_s=0.5, overrides=overrides)
    assert m["path_error_m"]["max"] == pytest.approx(0.005, abs=1e-12)


def test_an_empty_recorder_gives_empty_series_of_the_right_shapes():
    from tactile_servo.analysis.pad import PadSeriesRecorder

    s = PadSeriesRecorder().series()
    assert s.images.shape == (0, 0, 0) and s.q.shape == (0, 3) and s.velocity.shape == (0, 3)
    assert s.force_n.shape == (0,) and s.status == [] and s.start_s == s.end_s == 0.0


def test_the_pad_series_read_from_a_bag_are_those_written_to_it(tmp_path):
    """Each topic of a pad run to its series (images, joints, contact force, twist, status),
    through the codecs and a bag, sorted by stamp whatever the file order."""
    from rclpy.serialization import serialize_message

    from tactile_servo.analysis.pad import series_from_bag
    from tactile_servo.ros import topics
    from tactile_servo.ros.bag import BagWriter
    from tactile_servo.ros.codecs import (image_32fc1, jacobian_status_message,
                                          joint_state_message, pad_contact_message, to_time,
                                          twist_message)

    rng = np.random.default_rng(2)
    images = rng.uniform(0, 30, (3, 5, 8)).astype(np.float32)
    writer = BagWriter(tmp_path / "bag", flush_period_s=1e9)
    kinds = {topics.PAD_IMAGE: "sensor_msgs/msg/Image",
             topics.JOINT_STATES: "sensor_msgs/msg/JointState",
             topics.PAD_CONTACT: "geometry_msgs/msg/WrenchStamped",
             topics.PAD_TWIST: "geometry_msgs/msg/TwistStamped",
             topics.JACOBIAN_STATUS: "std_msgs/msg/Float64MultiArray"}
    for topic, kind in kinds.items():
        writer.add_topic(topics.absolute(topic), kind)
    values = {"status": "FOLLOWING", "step": 1, "steps_total": 4, "ncc": 0.93,
              "condition": 12.0, "update": "NONE", "update_norm": 0.0, "velocity_y": 0.001,
              "velocity_z": -0.002, "velocity_roll": 0.0, "travel_error": 0.0,
              "contact_force": 2.5, "recoveries": 0}
    for k in (2, 0, 1):  # out of stamp order in the file
        t = to_time(1.0 + 0.1 * k)
        messages = {topics.PAD_IMAGE: image_32fc1(images[k]),
                    topics.JOINT_STATES: joint_state_message(t, ["y", "z", "roll"],
                                                             [0.01 * k, 0.002, 0.0]),
                    topics.PAD_CONTACT: pad_contact_message(t, 1.5 + k),
                    topics.PAD_TWIST: twist_message(t, [0.001 * k, -0.001, 0.01]),
                    topics.JACOBIAN_STATUS: jacobian_status_message(t, {**values, "step": k})}
        messages[topics.PAD_IMAGE].header.stamp = t
        for topic, msg in messages.items():
            writer.write(topics.absolute(topic), serialize_message(msg), 10**9 + k)
    writer.close()
    s = series_from_bag(tmp_path / "bag")
    assert s.t_image == pytest.approx([1.0, 1.1, 1.2]) and np.array_equal(s.images, images)
    assert s.t_joints == pytest.approx([1.0, 1.1, 1.2])
    assert s.q == pytest.approx(np.array([[0.0, 0.002, 0.0], [0.01, 0.002, 0.0],
                                          [0.02, 0.002, 0.0]]))
    assert s.force_n.tolist() == [1.5, 2.5, 3.5]
    assert s.velocity == pytest.approx(np.array([[0.0, -0.001, 0.01], [0.001, -0.001, 0.01],
                                                 [0.002, -0.001, 0.01]]))
    assert [r["step"] for r in s.status] == [0, 1, 2]
    assert [r["t"] for r in s.status] == pytest.approx([1.0, 1.1, 1.2])
    assert s.status[0]["ncc"] == pytest.approx(0.93) and s.status[0]["status"] == "FOLLOWING"
    assert s.start_s == pytest.approx(1.0) and s.end_s == pytest.approx(1.2)
