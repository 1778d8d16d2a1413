"""The Bayesian search of a sweep: Optuna's TPE by ask-and-tell, each trial a parameter point
run on every scenario, scored by :func:`tactile_servo.studies.objective.objective`."""
from __future__ import annotations

from pathlib import Path

from tqdm import tqdm

from tactile_servo.spec.scenarios import Scenario
from tactile_servo.studies.dispatch import dispatch, make_tasks
from tactile_servo.studies.objective import objective
from tactile_servo.studies.spaces import Space, expand_point

__all__ = ["bayes_search"]


def bayes_search(client, experiment: str, scenarios: list[Scenario], space: list[Space],
                 budget: int, seed: int, out: Path, driver: str, timeout_s: float,
                 retry_failed: bool, batch: int, progress: bool, layout: str,
                 sets: tuple[str, ...] = (), figures: bool = True, start: dict | None = None,
                 effort_weight: float = 0.0):
    """Optuna's TPE by ask-and-tell: ``batch`` trials per round, each run on every scenario
    (with the fixed overrides ``sets``), until ``budget`` runs are spent; ``start`` (one value
    per dimension) is the first trial; ``effort_weight``: the objective's."""
    import optuna  # loaded only for a search

    if not space:
        raise ValueError("--search bayes needs --space")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize",
                                sampler=optuna.samplers.TPESampler(seed=seed))
    dists = {s.param: optuna.distributions.CategoricalDistribution(s.choices) if s.choices
             else optuna.distributions.IntDistribution(int(s.low), int(s.high)) if s.integer
             else optuna.distributions.FloatDistribution(s.low, s.high, log=s.log)
             for s in space}
    if start:
        study.enqueue_trial(start)
    trials_total = max(budget // max(len(scenarios), 1), 1)
    rows, points, scores = [], [], []
    with tqdm(total=trials_total * len(scenarios), unit="run", desc="search",
              disable=not progress) as bar:
        while len(points) < trials_total:
            n = min(batch, trials_total - len(points))
            trials = [study.ask(dists) for _ in range(n)]
            batch_points = [expand_point(space, t.params) for t in trials]
            tasks = make_tasks(experiment, scenarios, batch_points, out, driver, timeout_s,
                               first_point=len(points), layout=layout, sets=sets,
                               figures=figures)
            got = dispatch(client, tasks, out, retry_failed, bar)
            for k, (trial, point) in enumerate(zip(trials, batch_points)):
                j = len(points) + k
                score = objective([r for r in got if r["task"].point["point"] == j],
                                  effort_weight)
                study.tell(trial, score)
                scores.append(score)
            points += batch_points
            rows += got
    return rows, points, scores
