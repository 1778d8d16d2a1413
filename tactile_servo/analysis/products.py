"""What a run leaves besides its figures, whichever driver ran it (no ROS): a collection run's
DDMPC dataset or a teach run's demonstration, then ``metrics.json``."""
from __future__ import annotations

import json
from pathlib import Path

from tactile_servo.analysis.ddmpc_dataset import DatasetSpec, dataset_from_run
from tactile_servo.analysis.demonstration import cut_demonstration
from tactile_servo.spec.experiment import Experiment

__all__ = ["finish_run", "cut_dataset"]

METRICS_NAME = "metrics.json"


def finish_run(exp: Experiment, metrics: dict, series, source: str, out: Path,
               overrides: dict) -> None:
    """After the scoring: the run's data product (``experiment.dataset`` or
    ``experiment.demonstration``) into ``out`` and its entry in ``metrics``, then
    ``metrics.json``."""
    out.mkdir(parents=True, exist_ok=True)
    if exp.run.dataset.enabled:
        metrics["dataset"] = cut_dataset(exp, series, source, out / "dataset.npz")
    if exp.run.demonstration.enabled:
        metrics["demonstration"] = cut_demonstration(exp, overrides, series, source,
                                                     out / "demonstration.npz")
    (out / METRICS_NAME).write_text(json.dumps(metrics, indent=2))


def cut_dataset(exp: Experiment, series, source: str, target: Path) -> dict:
    """A collection run's dataset (experiment.dataset) from its series, written to ``target``."""
    cut = exp.run.dataset
    spec = DatasetSpec(cut.sample_every, cut.order, cut.outputs, cut.reference_m, cut.start_s,
                       cut.end_s if cut.end_s > 0 else float("inf"), cut.inputs,
                       cut.reference_lateral_m, cut.used_samples, cut.outputs_from)
    data = dataset_from_run(series, spec, cut.horizon, source)
    data.save(target)
    return {"file": str(target.resolve()), "samples": len(data.u), "rate_hz": data.rate_hz,
            "order": data.order, "eps_bar": data.eps_bar.tolist(), "source": data.source,
            "quality": data.quality}
