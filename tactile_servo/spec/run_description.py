"""What a run was, carried in its own bag: the experiment, the seed, the overrides (no ROS).

The runner publishes it once, latched, on ``/experiment/description`` (``std_msgs/String``, YAML),
before the simulator starts, so the recorder writes it among the bag's first messages and a bag
cut short by a crash still has it. ``tactile-servo analyze BAG`` needs nothing else: the
experiment travels as one self-contained document (``extends`` resolved), not as file names.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tactile_servo.spec.experiment import Experiment, experiment_from_document

__all__ = ["DESCRIPTION_FORMAT", "RunDescription", "DescriptionError"]

DESCRIPTION_FORMAT = "tactile_servo/run_description/1"


class DescriptionError(ValueError):
    """A bag without a (readable) run description."""


def _plain(value: Any) -> Any:
    """Only what YAML's safe dumper writes: tuples become lists, paths strings."""
    return json.loads(json.dumps(value, default=str))


@dataclass(frozen=True)
class RunDescription:
    experiment_path: str  # where the experiment came from (for messages and reports)
    document: dict  # Experiment.document(): the whole experiment, self-contained
    seed: int
    duration_s: float  # sim time the run was asked for (a crash may end the bag sooner)
    realtime: bool
    layout: str
    overrides: dict[str, dict] = field(default_factory=dict)  # node -> dotted -> value

    @classmethod
    def of(cls, exp: Experiment, *, seed: int, duration_s: float, realtime: bool, layout: str,
           overrides: dict[str, dict]) -> "RunDescription":
        return cls(str(exp.path), _plain(exp.document()), int(seed), float(duration_s),
                   bool(realtime), layout, _plain(overrides))

    def experiment(self) -> Experiment:
        return experiment_from_document(self.document, self.experiment_path)

    def to_yaml(self) -> str:
        return yaml.safe_dump({"format": DESCRIPTION_FORMAT, **asdict(self)}, sort_keys=False)

    @classmethod
    def from_yaml(cls, text: str, source: str | Path = "") -> "RunDescription":
        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise DescriptionError(f"{source}: the run description is not YAML ({exc})") from exc
        if not isinstance(doc, dict) or doc.get("format") != DESCRIPTION_FORMAT:
            raise DescriptionError(f"{source}: the run description has no format "
                                   f"{DESCRIPTION_FORMAT!r}")
        doc.pop("format")
        try:
            return cls(**doc)
        except TypeError as exc:
            raise DescriptionError(f"{source}: the run description: {exc}") from exc
