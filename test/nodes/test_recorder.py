"""bag_recorder on a running simulator: complete on a clean stop, up to the last second on SIGKILL."""
import signal

from rosbags.rosbag2 import Reader

from tactile_servo.paths import resolve_config_path
from tactile_servo.ros.bag import read_messages, stamp_ns
from tactile_servo.ros.skin_listener import SkinListener
from tactile_servo.run.processes import NodeProcess, wait_until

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


def test_sigkill_keeps_everything_the_recorder_had_flushed(tmp_path):
    """The recorder killed while recording: every frame it had flushed to disk (read from the
    live file before the kill) is still there afterwards, in order, none missing up to the
    last (how much a flush period holds is the writer's own test, on a fake clock)."""
    with SkinListener() as listener:
        rec, sim = start(tmp_path, "killed", 0.0)
        bag = tmp_path / "killed"

        def frames_on_disk() -> list:
            return [m for m in read_messages(bag) if m.topic == "/skin/frame"] \
                if (bag / "bag_0.mcap").exists() else []

        assert wait_until(lambda: listener.spin_once(0.01) or len(frames_on_disk()) >= 300, 60,
                          poll_s=0.0), rec.output()
        flushed = frames_on_disk()
        rec.proc.send_signal(signal.SIGKILL)
        rec.wait(10)
        sim.stop()
        rec.stop()
    frames = frames_on_disk()
    assert len(frames) >= len(flushed) >= 300
    assert [m.data for m in frames[:len(flushed)]] == [m.data for m in flushed]
    stamps = [stamp_ns(m.data) for m in frames]
    assert stamps == sorted(stamps)
    # every frame from the first to the last: 300 Hz, none missing
    assert len(frames) == round((stamps[-1] - stamps[0]) * 300e-9) + 1


def test_publish_times_are_when_each_message_was_sent(tmp_path):
    """With ``publish_times`` the recorder writes each message's source timestamp (the system
    clock when its writer sent it, as rosbag2 does) as the MCAP publish time, beside the log
    time on sim time; read back with the mcap library itself."""
    import time

    from mcap.reader import make_reader

    before = time.time_ns()
    with SkinListener() as listener:
        rec = NodeProcess("bag_recorder", overrides={
            "output_dir": str(tmp_path / "sent"), "use_sim_time": True, "publish_times": True,
            "topics": ["/skin/frame", "/clock"]}, log_path=tmp_path / "sent_recorder.log")
        sim = NodeProcess("bottle_sim", [resolve_config_path("bottle_sim.yaml")],
                          {"clock.duration_s": 0.5, "clock.max_realtime_factor": 1.0,
                           "clock.start_when_subscribed": ["skin/frame:2", "/clock"]},
                          log_path=tmp_path / "sent_sim.log")
        assert wait_until(lambda: listener.spin_once(0.01) or sim.poll() is not None, 60,
                          poll_s=0.0)
        assert sim.stop() == 0, sim.output()
        assert rec.stop() == 0, rec.output()
    after = time.time_ns()
    with open(tmp_path / "sent" / "bag_0.mcap", "rb") as f:
        frames = [(m.log_time, m.publish_time) for _, c, m in make_reader(f).iter_messages()
                  if c.topic == "/skin/frame"]
    assert len(frames) == 150, len(frames)
    logs, sent = zip(*frames)
    assert logs[0] < 10**9 < before  # sim time
    assert all(before < t < after for t in sent) and list(sent) == sorted(sent)
    # paced at real time: 150 frames of 4 ms take about 0.6 s of sending, not 0
    assert sent[-1] - sent[0] > 0.3e9
