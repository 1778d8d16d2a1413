"""bag_recorder on a running simulator: complete on a clean stop, up to the last second on SIGKILL."""
import signal

from rosbags.rosbag2 import Reader

from tactile_servo.bag import read_messages
from tactile_servo.graph import NodeProcess, wait_until
from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.skin_listener import SkinListener

SIM_TOPICS = ["skin/frame:2", "sim/contact_truth:2", "joint_states:2", "/clock:2", "skin/layout"]


def start(tmp_path, name, duration):
    rec = NodeProcess("bag_recorder", overrides={"output_dir": str(tmp_path / name),
                                                 "use_sim_time": True, "flush_period_s": 0.05},
                      log_path=tmp_path / f"{name}_recorder.log")
    sim = NodeProcess("bottle_sim", [resolve_config_path("bottle_sim.yaml")],
                      {"clock.duration_s": duration, "clock.max_realtime_factor": 1.0,
                       "clock.start_when_subscribed": SIM_TOPICS},
                      log_path=tmp_path / f"{name}_sim.log")
    return rec, sim


def test_clean_stop_gives_a_complete_rosbag2_folder(tmp_path):
    with SkinListener() as listener:  # the second subscriber the sim waits for
        rec, sim = start(tmp_path, "clean", 1.0)
        assert wait_until(lambda: listener.spin_once(0.01) or sim.poll() is not None, 60,
                          poll_s=0.0)
        assert sim.stop() == 0, sim.output()
        # until the recorder has written every frame to disk (it flushes every 50 ms)
        assert wait_until(lambda: sum(m.topic == "/skin/frame" for m in
                                      read_messages(tmp_path / "clean")) == 300, 30, 0.1), \
            rec.output()
        assert rec.stop() == 0, rec.output()
    with Reader(tmp_path / "clean") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
    assert counts["/skin/frame"] == 300 and counts["/sim/contact_truth"] == 300
    assert counts["/clock"] == 300 and counts["/joint_states"] == 300
    assert counts["/skin/layout"] == 1
    assert types["/skin/frame"] == "sensor_msgs/msg/Image"


def test_sigkill_keeps_everything_up_to_the_last_second(tmp_path):
    with SkinListener() as listener:
        rec, sim = start(tmp_path, "killed", 0.0)
        assert wait_until(lambda: listener.spin_once(0.01) or (
            listener.clock and listener.clock[-1] >= 3.0), 60, poll_s=0.0)
        rec.proc.send_signal(signal.SIGKILL)
        rec.wait(10)
        killed_at = listener.clock[-1]
        sim.stop()
        rec.stop()
    frames = [m for m in read_messages(tmp_path / "killed") if m.topic == "/skin/frame"]
    last = frames[-1].log_time_ns * 1e-9
    assert last > killed_at - 1.0 - 0.2, (last, killed_at)  # 1 s flush period, some slack
    stamps = [m.log_time_ns for m in frames]
    assert stamps == sorted(stamps) and len(frames) >= int((last - 0.1) * 300)
