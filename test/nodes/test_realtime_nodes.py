"""A node's realtime.* parameters, as ``ros2 run ... --ros-args -p realtime.*`` gives them: in
force for every thread before the middleware starts its own, refused in one line, invalid
values named."""
import os
import time
from pathlib import Path

import pytest

from tactile_servo.run.processes import NodeProcess, wait_until

REALTIME = {"realtime.policy": "fifo", "realtime.priority": 10, "realtime.lock_memory": True}


def root_may() -> bool:
    return os.geteuid() == 0 and Path("/usr/bin/setpriv").exists()


def threads(pid: int) -> dict[str, int]:
    """Each thread's name and scheduling policy."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            out[f"{(task / 'comm').read_text().strip()}:{task.name}"] = \
                os.sched_getscheduler(int(task.name))
        except (OSError, ProcessLookupError):
            continue
    return out


@pytest.mark.skipif(not root_may(), reason="needs root (CAP_SYS_NICE) and setpriv")
def test_every_thread_of_the_node_runs_at_its_priority_the_middlewares_too(tmp_path):
    with NodeProcess("tactile_features", overrides=REALTIME, log_path=tmp_path / "f.log") as p:
        # the middleware's threads (dds.*) exist once the node does
        assert wait_until(lambda: any(n.startswith("dds.") for n in threads(p.proc.pid)), 30.0)
        time.sleep(0.5)
        policies = threads(p.proc.pid)
        assert set(policies.values()) == {os.SCHED_FIFO}, policies
        assert os.sched_getparam(p.proc.pid).sched_priority == 10
        assert "refused" not in p.output()


@pytest.mark.skipif(not root_may(), reason="needs root and setpriv to take capabilities away")
def test_a_node_refused_its_priority_says_so_in_one_line_and_runs_on(tmp_path):
    drop = ["--bounding-set", "-sys_nice,-ipc_lock", "--inh-caps", "-sys_nice,-ipc_lock"]
    with NodeProcess("tactile_features", overrides=REALTIME, log_path=tmp_path / "f.log",
                     wrapper=["prlimit", "--rtprio=0", "--memlock=65536", "setpriv", *drop,
                              "--"]) as p:
        assert wait_until(lambda: "realtime.policy fifo" in p.output(), 30.0), p.output()
        assert wait_until(lambda: any(n.startswith("dds.") for n in threads(p.proc.pid)), 30.0)
        refused = [ln for ln in p.output().splitlines() if "refused" in ln]
        assert len(refused) == 2, refused  # one line each: the policy, the locked memory
        assert "running at normal priority" in p.output()
        assert set(threads(p.proc.pid).values()) == {os.SCHED_OTHER}
        p.check_running("tactile_features")  # and runs on
        assert p.stop() == 0


def test_an_invalid_realtime_parameter_stops_the_node_naming_it(tmp_path):
    with NodeProcess("forearm_ik", overrides={"realtime.policy": "fifo"},
                     log_path=tmp_path / "ik.log") as p:
        assert p.wait(60) == 2
        assert "parameter 'realtime.priority' = 0 is invalid" in p.last_line()
