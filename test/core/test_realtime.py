"""The nodes' real-time settings: read from the command line before a node exists, validated,
merged per process, applied to every thread; the runner's real-time profile by role."""
import os
import subprocess
import sys

import pytest

from tactile_servo.core.config import ConfigError
from tactile_servo.core.timing import DurationWindow
from tactile_servo.ros.realtime import (RealtimeConfig, given_parameters, process_config,
                                        realtime_config_of)
from tactile_servo.run.realtime_profile import load_profile


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_parameters_come_from_wildcard_then_own_sections_then_p_later_ones_winning(tmp_path):
    first = write(tmp_path, "a.yaml", """
/**:
  ros__parameters:
    realtime: {lock_memory: true, priority: 5}
ddmpc_controller:
  ros__parameters:
    realtime: {policy: fifo, priority: 60}
other_node:
  ros__parameters:
    realtime: {priority: 99}
""")
    second = write(tmp_path, "b.yaml", "/ddmpc_controller:\n  ros__parameters:\n"
                                       "    realtime: {cpu_affinity: [1]}\n")
    argv = ["exe", "--ros-args", "--params-file", first, "--params-file", second,
            "-p", "realtime.priority:=70", "-p", "other_node:realtime.priority:=3"]
    cfg = realtime_config_of(given_parameters(argv, "ddmpc_controller"))
    assert cfg == RealtimeConfig("fifo", 70, [1], True, True)
    # the other nodes' sections and their -p do not reach it; the shared ones do
    assert given_parameters(argv, "forearm_ik") == {"realtime.lock_memory": True,
                                                    "realtime.priority": 70}


def test_a_bad_value_is_refused_naming_the_realtime_parameter():
    with pytest.raises(ConfigError, match="'realtime.priority' = 120"):
        realtime_config_of({"realtime.policy": "fifo", "realtime.priority": 120})
    with pytest.raises(ConfigError, match="'realtime.priority' = 0 .*'fifo'"):
        realtime_config_of({"realtime.policy": "fifo"})
    with pytest.raises(ConfigError, match="'realtime.policy' = 'deadline'"):
        realtime_config_of({"realtime.policy": "deadline", "realtime.priority": 1})
    with pytest.raises(ConfigError, match="'realtime.priority' = 10 .*'other'"):
        realtime_config_of({"realtime.priority": 10})


def test_a_process_of_several_nodes_takes_the_most_urgent_settings():
    chain = RealtimeConfig("fifo", 80, [1], True)
    sim = RealtimeConfig("rr", 70, [0], False)
    normal = RealtimeConfig()
    assert process_config([normal, sim, chain]) == RealtimeConfig("fifo", 80, [], True, True)
    assert process_config([sim, chain]).cpu_affinity == [0, 1]
    assert process_config([normal]) == normal


def apply_in_child(cfg: RealtimeConfig, *prefix: str) -> subprocess.CompletedProcess:
    """apply_realtime in a fresh Python with a thread already running, under ``prefix``."""
    code = f"""
import os, threading, time
from tactile_servo.ros.realtime import RealtimeConfig, apply_realtime, thread_ids
stop = threading.Event(); t = threading.Thread(target=stop.wait); t.start()
for line in apply_realtime(RealtimeConfig{(cfg.policy, cfg.priority, cfg.cpu_affinity, cfg.lock_memory)!r}):
    print("REFUSED", line)
later = threading.Thread(target=stop.wait); later.start()  # started after: inherits
print("POLICIES", sorted({{os.sched_getscheduler(tid) for tid in thread_ids()}}))
print("PRIORITIES", sorted({{os.sched_getparam(tid).sched_priority for tid in thread_ids()}}))
print("CPUS", sorted(set.union(*[os.sched_getaffinity(tid) for tid in thread_ids()])))
print("LOCKED", [l.split()[1] for l in open("/proc/self/status") if l.startswith("VmLck")][0])
stop.set()
"""
    return subprocess.run([*prefix, sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)


def permitted() -> bool:
    try:
        param = os.sched_getparam(0)
        os.sched_setscheduler(0, os.sched_getscheduler(0), param)
    except OSError:
        return False
    return os.geteuid() == 0


@pytest.mark.skipif(not permitted(), reason="needs root (CAP_SYS_NICE, CAP_IPC_LOCK)")
def test_every_thread_gets_the_policy_and_cpus_and_the_memory_is_locked():
    cpu = sorted(os.sched_getaffinity(0))[-1]
    out = apply_in_child(RealtimeConfig("fifo", 10, [cpu], True)).stdout
    assert "REFUSED" not in out
    assert f"POLICIES [{os.SCHED_FIFO}]" in out and "PRIORITIES [10]" in out
    assert f"CPUS [{cpu}]" in out
    assert "LOCKED 0\n" not in out


@pytest.mark.skipif(not permitted() or not os.path.exists("/usr/bin/setpriv"),
                    reason="needs root and setpriv to take the capabilities away")
def test_without_the_capabilities_each_refusal_is_one_line_and_the_process_runs_on():
    drop = ["setpriv", "--bounding-set", "-sys_nice,-ipc_lock", "--inh-caps",
            "-sys_nice,-ipc_lock", "--"]
    # an rtprio limit of 0 and a small memlock limit, as for a normal user
    out = apply_in_child(RealtimeConfig("fifo", 10, [], True),
                         "prlimit", "--rtprio=0", "--memlock=65536", *drop).stdout
    refused = [line for line in out.splitlines() if line.startswith("REFUSED")]
    assert len(refused) == 2
    assert "realtime.lock_memory refused" in refused[0]
    assert "realtime.policy fifo priority 10 refused" in refused[1]
    assert "running at normal priority" in refused[1]
    assert f"POLICIES [{os.SCHED_OTHER}]" in out and "LOCKED 0" in out


def test_an_unavailable_cpu_is_said_and_the_process_keeps_its_own():
    out = apply_in_child(RealtimeConfig(cpu_affinity=[4095])).stdout
    assert "REFUSED realtime.cpu_affinity [4095]: none of the CPUs" in out
    assert f"CPUS {sorted(os.sched_getaffinity(0))}" in out


def test_the_shipped_profile_puts_the_chain_first_the_simulator_next_the_recorder_normal():
    profile = load_profile()
    nodes = ["bottle_sim", "tactile_features", "ddmpc_controller", "forearm_ik",
             "bag_recorder", "tactile_foxglove_bridge"]
    over = profile.overrides(nodes, "bottle_sim", "bag_recorder")
    assert set(over) == {"bottle_sim", "tactile_features", "ddmpc_controller", "forearm_ik"}
    chain = {over[n]["realtime.priority"] for n in ("tactile_features", "ddmpc_controller",
                                                     "forearm_ik")}
    assert len(chain) == 1 and chain.pop() > over["bottle_sim"]["realtime.priority"] > 0
    assert over["bottle_sim"]["realtime.policy"] in ("fifo", "rr")
    assert profile.layout == "chain" and profile.intra_process
    assert load_profile("none") is None


@pytest.mark.parametrize("text, name", [
    ("layout: chain\ncontrol: {policy: fifo, priority: 0}\nsimulator: {}\n",
     "control.priority"),
    ("layout: star\ncontrol: {}\nsimulator: {}\n", "layout"),
    ("control: {}\nsimulator: {}\nrecorder: {}\n", "recorder"),
    ("layout: processes\nintra_process: true\ncontrol: {}\nsimulator: {}\n", "intra_process"),
    ("control: {}\n", "simulator"),
])
def test_a_bad_profile_is_refused_naming_the_entry(tmp_path, text, name):
    with pytest.raises(ConfigError, match=f"parameter '{name}'"):
        load_profile(write(tmp_path, "profile.yaml", text))


def test_the_duration_window_keeps_the_newest_in_order_and_summarises_them():
    window = DurationWindow(4)
    assert len(window) == 0 and window.percentiles_ms([50, 99]) != [0.0, 0.0]
    for seconds in (0.001, 0.002, 0.003, 0.004, 0.005, 0.006):
        window.add(seconds)
    assert len(window) == 4 and list(window.values) == [0.003, 0.004, 0.005, 0.006]
    summary = window.summary("x")
    assert summary["x_max_ms"] == pytest.approx(6.0)
    assert summary["x_p50_ms"] == pytest.approx(4.5)
    assert window.percentiles_ms([0, 100]) == pytest.approx([3.0, 6.0])
