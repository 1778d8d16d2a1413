"""The project's child processes: node executables started as ``ros2 run`` would, isolated on the
local machine.

Every process started here runs with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (Fast DDS would
otherwise multicast out of the machine) and a ``ROS_DOMAIN_ID`` reserved for this run: a lock
file per domain id under the temp folder keeps concurrent runs on one machine apart.
No rclpy import: this module only prepares environments and manages child processes.
"""
from __future__ import annotations

import ctypes
import fcntl
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Sequence

__all__ = ["isolate_ros_environment", "reserve_domain_id", "find_node_executable",
           "NodeProcess", "NodeExitedError", "stop_all"]

PACKAGE = "tactile_servo"
_LOCKS: dict[int, int] = {}


def reserve_domain_id() -> int:
    """A ROS domain id (1..100) no other tactile_servo run on this machine holds."""
    lock_dir = Path(tempfile.gettempdir())
    start = random.SystemRandom().randrange(1, 101)
    for k in range(100):
        domain = 1 + (start + k) % 100
        fd = os.open(lock_dir / f"tactile_servo_ros_domain_{domain}.lock", os.O_CREAT | os.O_RDWR)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _LOCKS[domain] = fd  # held until this process exits
        return domain
    raise RuntimeError("all ROS domain ids 1..100 are held by other tactile_servo runs")


def isolate_ros_environment(env: dict | None = None, domain_id: int | None = None) -> dict:
    """Set (in ``env``, default ``os.environ``) what every project process needs.

    LOCALHOST discovery, a reserved domain id (unless one is given or already reserved here),
    and ``AMENT_PREFIX_PATH`` including this Python's prefix (the ROS wheels do not set it).
    Call before importing rclpy.
    """
    env = os.environ if env is None else env
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if domain_id is None:
        domain_id = next(iter(_LOCKS), None) if _LOCKS else reserve_domain_id()
    env["ROS_DOMAIN_ID"] = str(domain_id)
    prefixes = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        prefixes.append(sys.prefix)
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(prefixes)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def find_node_executable(name: str) -> str:
    """Path of an installed node executable, looked up like ``ros2 run``: ``lib/tactile_servo``
    under the ament prefixes (colcon/apt), then the running Python's scripts folder (pip)."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) + [sys.prefix]:
        if prefix:
            candidate = Path(prefix) / "lib" / PACKAGE / name
            if candidate.is_file() and os.access(candidate, os.X_OK):
                return str(candidate)
    scripts = Path(sys.executable).parent / name
    if scripts.is_file():
        return str(scripts)
    found = shutil.which(name)
    if found:
        return found
    raise FileNotFoundError(f"node executable '{name}' of {PACKAGE} is not installed "
                            f"(pip install . or colcon build)")


class NodeExitedError(RuntimeError):
    """A node process ended while the runner needed it; ``reason`` is the last line it wrote
    (a node that refuses its parameters says which and why in that line)."""

    def __init__(self, node: str, code: int, reason: str, log: Path | None):
        self.node, self.code, self.reason = node, code, reason
        where = f" (log: {log})" if log else ""
        super().__init__(f"node {node} exited with code {code}: {reason or 'no output'}{where}")


def stop_all(procs: Sequence["NodeProcess"], timeout_s: float = 5.0) -> list[int]:
    """Stop several children at once: SIGINT to all, then SIGTERM, then SIGKILL to those still
    running after ``timeout_s`` each round (in parallel: a graph stops in one child's shutdown
    time, not in the sum of them); their exit codes, in order."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        sent = [p for p in procs if p._signal(sig)]
        deadline = time.monotonic() + timeout_s
        for p in sent:
            try:
                p.proc.wait(max(deadline - time.monotonic(), 0.0))
                p.stopped_by = sig
            except subprocess.TimeoutExpired:
                continue
        if all(p.proc.poll() is not None for p in procs):
            break
    return [p._close_log() for p in procs]


class NodeProcess:
    """One node executable as a child process: ``<exe> --ros-args --params-file F -p k:=v``.

    Stops with SIGINT (the nodes' clean shutdown path), then SIGTERM, then SIGKILL. Output goes
    to ``log_path`` (or is inherited). ``wrapper``: a command that runs the executable (e.g.
    ``setpriv ... --``, which execs it: the process is still the node's).
    """

    def __init__(self, executable: str, params_files: Sequence[str | Path] = (),
                 overrides: dict | None = None, remaps: dict | None = None,
                 log_path: str | Path | None = None, env: dict | None = None,
                 extra_args: Sequence[str] = (), wrapper: Sequence[str] = ()):
        args = [*wrapper, find_node_executable(executable), *extra_args, "--ros-args"]
        for f in params_files:
            args += ["--params-file", str(f)]
        for k, v in (overrides or {}).items():
            args += ["-p", f"{k}:={_ros_literal(v)}"]
        for k, v in (remaps or {}).items():
            args += ["-r", f"{k}:={v}"]
        self.args = args
        self.stopped_by: signal.Signals | None = None
        self.log_path = Path(log_path) if log_path else None
        self._log = open(self.log_path, "wb") if self.log_path else None
        self.proc = subprocess.Popen(args, env=isolate_ros_environment(dict(env or os.environ)),
                                     stdout=self._log, stderr=subprocess.STDOUT if self._log else None,
                                     start_new_session=True, preexec_fn=_end_with_parent)

    def poll(self) -> int | None:
        return self.proc.poll()

    def wait(self, timeout: float | None = None) -> int:
        return self.proc.wait(timeout)

    def stop(self, timeout_s: float = 5.0) -> int:
        """Stop the child (and anything it started); returns its exit code. ``stopped_by``:
        the signal that ended it (None if it had ended by itself)."""
        return stop_all([self], timeout_s)[0]

    def _signal(self, sig: signal.Signals) -> bool:
        """Send ``sig`` to the child's group if it still runs; whether it was sent."""
        if self.proc.poll() is not None:
            return False
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            return False
        return True

    def _close_log(self) -> int:
        code = self.proc.wait()
        if self._log:
            self._log.close()
            self._log = None
        return code

    def kill(self) -> int:
        """SIGKILL the child and its group at once (fault injection: no clean shutdown)."""
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        return self.stop()

    def output(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path else ""

    def last_line(self) -> str:
        """The last line the process wrote (its reason, when it stopped by itself)."""
        if self._log:
            self._log.flush()
        lines = [ln.strip() for ln in self.output().splitlines() if ln.strip()]
        return lines[-1] if lines else ""

    def check_running(self, name: str) -> None:
        """NodeExitedError quoting the node's own last line, if it has ended."""
        code = self.proc.poll()
        if code is not None:
            raise NodeExitedError(name, code, self.last_line(), self.log_path)

    def __enter__(self) -> "NodeProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _end_with_parent() -> None:
    """In the child before it runs the node: SIGTERM when the runner dies without stopping it
    (killed, timed out). An orphaned node would run on, at its real-time priority too."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


_PR_SET_PDEATHSIG = 1  # <sys/prctl.h>


def _ros_literal(v) -> str:
    """A ``-p name:=value`` value: YAML, strings quoted (``skin/frame:2``, ``yes`` stay strings)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_ros_literal(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(v) if isinstance(v, float) else str(v)


def wait_until(predicate, timeout_s: float, poll_s: float = 0.01) -> bool:
    """Poll ``predicate`` until it is true or ``timeout_s`` passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())
