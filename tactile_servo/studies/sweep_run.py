"""One run of a sweep, in its own process: ``python -m tactile_servo.studies.sweep_run TASK_JSON``.

:func:`tactile_servo.studies.dispatch.execute` starts it (and kills it past the task's time
limit). The run writes ``metrics.json`` (and its plots) into the task's folder; an exception is
written to ``error.txt`` there and the exit code is 1.
"""
from __future__ import annotations

import json
import sys
import traceback
from pathlib import Path

from tactile_servo.run import run


def main(argv: list[str]) -> int:
    task = json.loads(argv[1])
    out = Path(task["out"])
    try:
        run(task["experiment"], out, driver=task["driver"], layout=task["layout"],
            seed=task["seed"], sets=task["sets"], overwrite=True,
            figures=task.get("figures", True), duration_s=task.get("duration_s"))
    except Exception:
        (out / "error.txt").write_text(traceback.format_exc())
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
