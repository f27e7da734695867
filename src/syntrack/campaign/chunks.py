"""A study as chunks of runs: what one task simulates (the task is `study.run_chunk`).

A chunk is the run indices start..stop-1 of a study. Its rows depend only on the study
(scenario, variations, master seed) and the run indices (`montecarlo.run_seed(S, i)`), never
on the chunking, the worker or the number of workers, so any executor gives the same rows.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from syntrack.errors import UserError

MIN_TASK_RUNS = 1024  # a task is at least this many runs (fewer only in a smaller study) ...
TASK_ROBOT_STEPS = 20_000_000  # ... and about this much work: seconds on one core
TASKS_PER_WORKER = 4  # a small study is still split so that every worker gets some


@dataclass(frozen=True)
class Chunk:
    """Runs start..stop-1 of a study."""

    start: int
    stop: int

    @property
    def runs(self) -> int:
        return self.stop - self.start

    def __str__(self) -> str:
        return f"runs {self.start}..{self.stop - 1}"


@dataclass(frozen=True)
class StudySpec:
    """What a worker needs to simulate any chunk of a study; plain data, so it pickles.

    `scenario` is Scenario.model_dump() of the resolved scenario (the Setup is rebuilt from it
    in the worker, once per process and study)."""

    scenario: dict
    label: str
    variations: tuple  # of montecarlo.Variation
    master_seed: int
    n_runs: int


def default_chunk_runs(n_runs: int, n_steps: int, n_workers: int) -> int:
    """Runs per task: about TASK_ROBOT_STEPS of work and at least MIN_TASK_RUNS, but no more
    than a share of the study that gives each of n_workers TASKS_PER_WORKER tasks (and never
    below MIN_TASK_RUNS for that), and no more than the study."""
    by_work = math.ceil(TASK_ROBOT_STEPS / max(1, n_steps))
    by_share = math.ceil(n_runs / (TASKS_PER_WORKER * max(1, n_workers)))
    return max(1, min(n_runs, max(MIN_TASK_RUNS, min(by_work, by_share))))


def plan(n_runs: int, chunk_runs: int) -> list[Chunk]:
    """The chunks of a study of n_runs: chunk_runs each, the last one shorter."""
    if chunk_runs < 1:
        raise UserError(f"--chunk-runs: expected an integer >= 1, got {chunk_runs}")
    return [Chunk(start, min(n_runs, start + chunk_runs))
            for start in range(0, n_runs, chunk_runs)]


_SETUPS: dict = {}  # per process: the Setups of the last studies seen, keyed by their scenario
_SETUPS_KEPT = 8  # a compare's controllers each have their own


def setup_of(scenario: dict, label: str):
    """The Setup of Scenario.model_dump() `scenario`, built once per process."""
    from syntrack.scenario import Setup
    from syntrack.scenario.schema import Scenario

    key = label, json.dumps(scenario, sort_keys=True, default=str)
    if key not in _SETUPS:
        if len(_SETUPS) >= _SETUPS_KEPT:
            del _SETUPS[next(iter(_SETUPS))]
        _SETUPS[key] = Setup.of(Scenario.model_validate(scenario), label)
    return _SETUPS[key]


def chunk_failed(spec: StudySpec, chunk: Chunk, exc: BaseException | None = None) -> str:
    """The one line that says a chunk failed: its runs, the study's seed, its error."""
    where = f"{chunk} of the study with seed {spec.master_seed}"
    return where if exc is None else f"{where}: {exc}"
