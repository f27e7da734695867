"""Metrics-only batches of robots split into slices run by an executor, put back in order.

What `tune` (a generation: its candidates x runs) and `compare` (each controller's runs) hand
to --workers / --scheduler. A robot's result depends only on its own inputs (its seed,
components and initial state), never on the other robots of its batch, so the slices'
results concatenated in robot order are the whole batch's, bit for bit.

A task is one slice: `run_slice(specs, part)` rebuilds the batch's Setup in the worker from
plain data (once per process and scenario, as `study.run_chunk` does) and simulates the
slice's robots with their own `simulate_batch` changes (seed=[...], controller=[...], ...).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from syntrack.campaign.chunks import TASK_ROBOT_STEPS, TASKS_PER_WORKER, setup_of
from syntrack.campaign.executor import SchedulerLost

MIN_SLICE_ROBOTS = 16  # a generation is small: a slice is at least this many robots
# simulate_batch changes given per robot: a sequence of N (initial_state: an (N, 5) array)
PER_ROBOT = ("seed", "controller", "plant", "torque_noise", "actuator", "sensors",
             "initial_state")
# BatchResult fields with a leading robot axis (the others are the batch's, shared)
ROBOT_AXIS = ("acc", "recovery_s", "n_valid", "cause", "diverged_at_s", "transcendentals")


@dataclass(frozen=True)
class SetupSpec:
    """A Setup as plain data (it pickles): Scenario.model_dump() and the label."""

    scenario: dict
    label: str

    @classmethod
    def of(cls, setup) -> SetupSpec:
        return cls(setup.scenario.model_dump(), setup.label)


@dataclass(frozen=True)
class Slice:
    """Robots start..stop-1 of batch `batch` of a call, with their own changes."""

    batch: int
    start: int
    stop: int
    changes: dict

    def __str__(self) -> str:
        return f"robots {self.start}..{self.stop - 1}"


def robots_of(changes: dict) -> int | None:
    """How many robots the changes give one each (None: every one is shared)."""
    lengths = {len(v) for k, v in changes.items() if k in PER_ROBOT and _per_robot(k, v)}
    if len(lengths) > 1:
        raise ValueError(f"per-robot changes of different lengths: {sorted(lengths)}")
    return lengths.pop() if lengths else None


def _per_robot(key: str, value) -> bool:
    if key == "initial_state":
        return np.ndim(value) == 2
    return isinstance(value, list | tuple | np.ndarray)


def cut(changes: dict, start: int, stop: int) -> dict:
    """The changes of robots start..stop-1 (shared ones as they are)."""
    return {k: (v[start:stop] if k in PER_ROBOT and _per_robot(k, v) else v)
            for k, v in changes.items()}


def slice_robots(n_robots: int, n_steps: int, workers: int) -> int:
    """Robots per slice: a share of the batch that gives each worker TASKS_PER_WORKER slices,
    at least MIN_SLICE_ROBOTS, at most about TASK_ROBOT_STEPS of work, at most the batch."""
    by_share = math.ceil(n_robots / (TASKS_PER_WORKER * max(1, workers)))
    by_work = math.ceil(TASK_ROBOT_STEPS / max(1, n_steps))
    return max(1, min(n_robots, by_work, max(MIN_SLICE_ROBOTS, by_share)))


def run_slice(specs: tuple[SetupSpec, ...], part: Slice):
    """The task: the slice's robots simulated together, metrics only (a BatchResult)."""
    spec = specs[part.batch]
    return setup_of(spec.scenario, spec.label).simulate_batch(record=False, **part.changes)


def concat(parts: list) -> Any:
    """BatchResults of consecutive slices as one: per-robot fields concatenated, the
    batch's own fields taken from the first (they must be equal in every slice)."""
    first = parts[0]
    for f in dataclasses.fields(first):
        if f.name in ROBOT_AXIS or f.name == "log":
            continue
        a = getattr(first, f.name)
        for p in parts[1:]:
            if not np.array_equal(a, getattr(p, f.name)):
                raise ValueError(f"slices differ in BatchResult.{f.name}, not per robot")
    return dataclasses.replace(
        first, log=None, **{k: np.concatenate([getattr(p, k) for p in parts])
                            for k in ROBOT_AXIS})


def simulate(executor, setups: list, changes: list[dict],
             describe: Callable[[int, Slice], str] | None = None) -> list:
    """`setups[b].simulate_batch(record=False, **changes[b])` for every b, each batch split
    into slices that run on the (entered) executor together; the BatchResults in order.
    `describe(b, slice)` names a slice in the error of a worker that died running it."""
    specs = tuple(SetupSpec.of(s) for s in setups)
    parts = []
    for b, (setup, c) in enumerate(zip(setups, changes, strict=True)):
        n = robots_of(c) or 1
        k = slice_robots(n, setup.n_steps, executor.workers)
        parts += [Slice(b, a, min(n, a + k), cut(c, a, min(n, a + k))) for a in range(0, n, k)]
    done = {}
    name = (lambda part: describe(part.batch, part)) if describe is not None else str
    for part, result in executor.run(run_slice, parts, specs, describe=name):
        done[part.batch, part.start] = result
    return [concat([done[p.batch, p.start] for p in parts if p.batch == b])
            for b in range(len(setups))]


class OnExecutor:
    """A Setup whose metrics-only batches run on an executor (`simulate`); everything else,
    recorded batches included, is the Setup's own, and so is every batch once the executor
    has lost its scheduler (a tune's search stopped by that finishes here). `what` names the
    work in the error of a slice given up (e.g. "the tune of paper-eight with seed 3").

    A scheduler lost under a batch raises SchedulerLost when `raise_lost` (a tune's search
    stops on it, as on Ctrl-C); otherwise (the final choice, held-out runs and checks after
    it) that batch runs here instead, the same bits, and so does every one after it."""

    def __init__(self, setup, executor, what: str, raise_lost: bool = True):
        self._setup, self._executor, self._what = setup, executor, what
        self._raise_lost = raise_lost

    def __getattr__(self, name: str):
        return getattr(self._setup, name)

    def simulate_batch(self, record: bool = True, **changes):
        if record or self._executor.lost:
            return self._setup.simulate_batch(record=record, **changes)
        try:
            return simulate(self._executor, [self._setup], [changes],
                            lambda b, part: f"{self._what}: {part} of a batch")[0]
        except SchedulerLost:
            if self._raise_lost:
                raise
            return self._setup.simulate_batch(record=False, **changes)
