"""The numeric encodings of the graph's per-step records and of "no contact", and the readers of
the encodings that older bags carry (no ROS process: message classes only)."""
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray

from tactile_servo.core.bottle.features import TactileFeatures
from tactile_servo.core.errors import InputError
from tactile_servo.ros.codecs import (CONTACT_INFO, DDMPC_STATUS, JACOBIAN_STATUS,
                                      contact_info_message, features_message,
                                      read_ddmpc_status, read_features_message,
                                      read_jacobian_status, to_time)

pytestmark = pytest.mark.core


def test_a_numeric_record_names_its_elements_in_its_dimension_label_and_reads_back_typed():
    values = {"status": "FALLBACK_SOLVER_FAILED", "ok": False, "iterations": 7,
              "solve_time_ms": 0.123456789, "max_abs_sigma": 1e-3, "slack_ratio": math.inf,
              "alpha_rad": -0.0123456789123, "data_swaps": 2}
    msg = deserialize_message(serialize_message(DDMPC_STATUS.message(4.004, values)),
                              Float64MultiArray)  # as a bag holds it
    (dim,) = msg.layout.dim
    assert dim.label == ("stamp_s,status,ok,iterations,solve_time_ms,max_abs_sigma,slack_ratio,"
                         "alpha_rad,data_swaps")
    assert dim.size == dim.stride == len(msg.data) == 9
    assert msg.data[1] == 3.0  # the index of the status among StepStatus's values
    assert read_ddmpc_status(msg) == {"t": 4.004, **values}  # every number to the last digit
    msg.layout.dim[0].label = "stamp_s,something_else"
    with pytest.raises(InputError, match="layout.dim"):
        read_ddmpc_status(msg)
    with pytest.raises(InputError, match="data"):
        JACOBIAN_STATUS.read(Float64MultiArray(layout=JACOBIAN_STATUS.message(0.0, {
            **{f: 0.0 for f in JACOBIAN_STATUS.fields}, "status": "FOLLOWING",
            "update": "NONE"}).layout, data=[0.0, 99.0] + [0.0] * 10))


def test_no_contact_is_an_infinite_variance_and_the_old_minus_one_still_reads_as_no_contact():
    lost = TactileFeatures(1.0, False, 0.14, 0.0, 0.0, 0.0, 0.0, 0)
    msg = features_message(lost)
    assert msg.pose.covariance[0] == math.inf and msg.twist.covariance[0] == math.inf
    assert not read_features_message(msg).in_contact
    msg.pose.covariance[0] = -1.0  # bags recorded before the change
    assert not read_features_message(msg).in_contact
    touching = features_message(TactileFeatures(1.0, True, 0.14, 0.0, 0.01, 2.0, 1e-4, 5))
    assert read_features_message(touching).in_contact and not any(touching.pose.covariance)
    info = CONTACT_INFO.read(contact_info_message(TactileFeatures(1.0, True, 0.14, 0.0, 0.01,
                                                                  2.0, 1e-4, 5)))
    assert info == {"t": 1.0, "normal_force_n": 2.0, "contact_area_m2": 1e-4,
                    "region_tactels": 5, "in_contact": True}


def _old_status(values: dict[str, str], stamp_s: float) -> DiagnosticArray:
    msg = DiagnosticArray(status=[DiagnosticStatus(
        name="ddmpc", values=[KeyValue(key=k, value=v) for k, v in values.items()])])
    msg.header.stamp = to_time(stamp_s)
    return msg


def test_statuses_of_bags_recorded_as_diagnostic_text_read_as_the_same_typed_records():
    old = _old_status({"status": "SOLVED", "solver_status": "DAQP_SOLVED", "ok": "true",
                       "iterations": "5", "solve_time_ms": "0.1520", "max_abs_sigma": "0",
                       "slack_ratio": "0.25", "alpha_rad": "0.0123", "data_swaps": "0"}, 2.5)
    assert read_ddmpc_status(old) == {
        "status": "SOLVED", "ok": True, "iterations": 5, "solve_time_ms": 0.152,
        "max_abs_sigma": 0.0, "slack_ratio": 0.25, "alpha_rad": 0.0123, "data_swaps": 0,
        "t": 2.5}
    pad = read_jacobian_status(_old_status({
        "status": "FOLLOWING", "step": "3", "steps_total": "40", "ncc": "0.950000",
        "condition": "12.5", "update": "UPDATED", "update_norm": "0.5",
        "velocity": "0.001,-0.0005,0.01", "travel_error": "0.0002", "message": ""}, 0.3))
    assert pad["step"] == 3 and pad["update"] == "UPDATED" and pad["t"] == pytest.approx(0.3)
    assert (pad["velocity_y"], pad["velocity_z"], pad["velocity_roll"]) == (0.001, -0.0005,
                                                                            0.01)
